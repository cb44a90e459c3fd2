"""RplidarLaser: a Slamtec RPLIDAR A1 as a LaserSource.

Handshake: motor on (DTR low on the A1's USB adapter, as the `rplidar` package
does), stop, health (an "error" status refuses to start: power-cycle it), info,
then scan; the 5-byte nodes are assembled into one `Scan` per revolution (between
two start flags; the first, partial revolution is dropped). Angles: the device
counts clockwise from its front, the `Scan` counter-clockwise (REP-103), sorted;
distance 0 (no return) is +inf, as rplidar_ros does, and a return nearer than
0.15 m is -inf (REP 117). Stamped with this host's monotonic clock when the
revolution completed. close() stops the scan and the motor.
"""

from __future__ import annotations

import math

import numpy as np
import serial

from core.records import Scan, frozen_array
from drivers.laser import rplidar_protocol as rp
from drivers.laser.errors import LaserUnavailable
from drivers.laser.source import LaserSource, exchange

RANGE_MIN_M = 0.15
RANGE_MAX_M = 12.0
HANDSHAKE_TIMEOUT_S = 1.0


class RplidarLaser(LaserSource):
    name = "RPLIDAR A1"

    def __init__(self, port: str, *, baud: int = 115200, **kwargs: object) -> None:
        super().__init__(port, baud=baud, **kwargs)  # type: ignore[arg-type]
        self._parser = rp.RplidarParser()
        self._nodes: list[rp.Node] = []
        self._synced = False
        self.health: rp.Health | None = None
        self.motor_on = False

    @property
    def corrupt_frames(self) -> int:
        return self._parser.bad_nodes

    def set_motor(self, port: serial.SerialBase, on: bool) -> None:
        port.dtr = not on  # the A1 adapter's motor enable is active low on DTR
        self.motor_on = on

    def _ask(self, port: serial.SerialBase, request: bytes, kind: type) -> object:
        reply = exchange(port, request, self._parser.feed, lambda m: isinstance(m, kind), HANDSHAKE_TIMEOUT_S)
        if reply is None:
            raise LaserUnavailable(f"no {kind.__name__} reply from {self.port} within {HANDSHAKE_TIMEOUT_S:g} s "
                                   "(is it an RPLIDAR at 115200 baud, and is it powered?)")
        return reply

    def _handshake(self, port: serial.SerialBase) -> None:
        self.set_motor(port, True)
        port.write(rp.STOP)
        exchange(port, b"", self._parser.feed, lambda m: False, 0.05)  # let a running stream drain
        self._parser.reset()
        port.reset_input_buffer()
        health = self._ask(port, rp.GET_HEALTH, rp.Health)
        assert isinstance(health, rp.Health)
        self.health = health
        if health.status == "error":
            raise LaserUnavailable(f"{self.port}: the RPLIDAR reports a health error (code {health.error_code}); "
                                   "power-cycle it")
        info = self._ask(port, rp.GET_INFO, rp.DeviceInfo)
        assert isinstance(info, rp.DeviceInfo)
        self.device = {"model": str(info.model), "firmware": f"{info.firmware[0]}.{info.firmware[1]:02d}",
                       "hardware": str(info.hardware), "serial": info.serial_number, "health": health.status}
        desc = self._ask(port, rp.SCAN, rp.Descriptor)
        if desc != rp.Descriptor(5, rp.SEND_MULTI, rp.TYPE_SCAN):
            raise LaserUnavailable(f"{self.port}: unexpected scan descriptor {desc}")
        self._nodes, self._synced = [], False

    def _stop(self, port: serial.SerialBase) -> None:
        port.write(rp.STOP)
        self.set_motor(port, False)

    def _feed(self, data: bytes, now_s: float) -> list[Scan]:
        scans = []
        for message in self._parser.feed(data):
            if not isinstance(message, rp.Node):
                continue
            if message.new_scan:
                if self._synced and self._nodes:
                    scans.append(nodes_to_scan(self._nodes, now_s))
                self._nodes, self._synced = [], True
            if self._synced:
                self._nodes.append(message)
        return scans


def nodes_to_scan(nodes: list[rp.Node], stamp_s: float) -> Scan:
    """One revolution of nodes as a REP 117 `Scan` in the sensor frame, angles ascending."""
    cw_deg = np.array([n.angle_deg for n in nodes])
    mm = np.array([n.distance_mm for n in nodes])
    angles = np.mod(-np.radians(cw_deg) + math.pi, 2.0 * math.pi) - math.pi
    ranges = np.where(mm > 0.0, mm / 1000.0, np.inf)
    ranges = np.where(ranges < RANGE_MIN_M, -np.inf, ranges)
    order = np.argsort(angles, kind="stable")
    return Scan(stamp_s, frozen_array(angles[order]), frozen_array(ranges[order]), RANGE_MIN_M, RANGE_MAX_M)
