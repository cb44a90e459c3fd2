"""UrgLaser: a Hokuyo URG (URG-04LX and kin) over SCIP 2.0, as a LaserSource.

Handshake: QT (stop whatever runs), SCIP2.0 (switch from SCIP 1.1; "already" is
fine), VV (vendor, product, firmware, serial) and PP (DMIN/DMAX, ARES, AMIN/AMAX,
AFRT), then MD over AMIN..AMAX with 3-character ranges until QT. Each scan becomes
a `Scan` in the sensor frame: beam angle (step - AFRT) * 2 pi / ARES counter-
clockwise, range in metres; 0 (no object within range) and values above DMAX are
+inf, the other error codes (1-19) NaN (REP 117). Stamps are the sensor's 24-bit
millisecond clock unwrapped and put on this host's monotonic clock by the smallest
offset seen (so transmission delay does not jitter them).
"""

from __future__ import annotations

import math

import numpy as np
import serial

from core.records import Scan, frozen_array
from drivers.laser import scip
from drivers.laser.errors import LaserUnavailable
from drivers.laser.source import LaserSource, exchange

HANDSHAKE_TIMEOUT_S = 1.0


class UrgLaser(LaserSource):
    name = "Hokuyo URG"

    def __init__(self, port: str, *, baud: int = 115200, cluster: int = 1, **kwargs: object) -> None:
        super().__init__(port, baud=baud, **kwargs)  # type: ignore[arg-type]
        if not 1 <= cluster <= 99:
            raise ValueError(f"cluster must be 1-99 steps, got {cluster}")
        self.cluster = cluster
        self._parser = scip.ScipParser()
        self._clock = scip.TimestampUnwrapper()
        self._offset_s = math.inf
        self.params: dict[str, str] = {}
        self._request = b""
        self.echo_mismatches = 0

    @property
    def corrupt_frames(self) -> int:
        return self._parser.corrupt_replies + self.echo_mismatches

    def _ask(self, port: serial.SerialBase, command: bytes, statuses: tuple[str, ...]) -> scip.Reply:
        echo = command.strip()
        reply = exchange(port, command, self._parser.feed,
                         lambda m: isinstance(m, scip.Reply) and m.echo == echo, HANDSHAKE_TIMEOUT_S)
        if not isinstance(reply, scip.Reply):
            raise LaserUnavailable(f"no SCIP 2.0 reply to {echo.decode()} from {self.port} "
                                   f"within {HANDSHAKE_TIMEOUT_S:g} s (is it a Hokuyo URG, and is it on?)")
        if reply.status not in statuses:
            raise LaserUnavailable(f"{self.port}: {echo.decode()} answered status {reply.status}")
        return reply

    def _handshake(self, port: serial.SerialBase) -> None:
        port.write(scip.QT)
        exchange(port, b"", self._parser.feed, lambda m: isinstance(m, scip.Reply) and m.echo == b"QT", 0.3)
        self._parser.reset()
        port.reset_input_buffer()
        # A sensor in SCIP 1.1 answers "SCIP2.0" without a 2.0 status line; VV tells whether it switched.
        exchange(port, scip.SCIP2, self._parser.feed, lambda m: isinstance(m, scip.Reply), 0.3)
        self.device = self._ask(port, scip.VV, (scip.STATUS_OK,)).as_dict()
        self.params = self._ask(port, scip.PP, (scip.STATUS_OK,)).as_dict()
        try:
            self._amin, self._amax = int(self.params["AMIN"]), int(self.params["AMAX"])
            self._afrt, self._ares = int(self.params["AFRT"]), int(self.params["ARES"])
            self._dmin_mm, self._dmax_mm = int(self.params["DMIN"]), int(self.params["DMAX"])
        except (KeyError, ValueError) as error:
            raise LaserUnavailable(f"{self.port}: PP reply lacks a usable {error}") from error
        command = scip.md_command(self._amin, self._amax, self.cluster)
        self._ask(port, command, (scip.STATUS_OK,))
        self._request = command.strip()

    def _stop(self, port: serial.SerialBase) -> None:
        port.write(scip.QT)  # QT stops the scans and switches the laser off

    def _feed(self, data: bytes, now_s: float) -> list[Scan]:
        scans = []
        for message in self._parser.feed(data):
            if not isinstance(message, scip.ScanReply) or message.status != scip.STATUS_SCAN:
                continue
            # The echo carries no checksum: it must repeat the request up to the remaining-scans count.
            if message.echo[:13] != self._request[:13]:
                self.echo_mismatches += 1
                continue
            scans.append(self._to_scan(message, now_s))
        return scans

    def _to_scan(self, reply: scip.ScanReply, now_s: float) -> Scan:
        device_s = self._clock.unwrap(reply.timestamp_ms) / 1000.0
        self._offset_s = min(self._offset_s, now_s - device_s)
        return ranges_to_scan(reply, self._afrt, self._ares, self._dmin_mm, self._dmax_mm, device_s + self._offset_s)


def ranges_to_scan(reply: scip.ScanReply, afrt: int, ares: int, dmin_mm: int, dmax_mm: int, stamp_s: float) -> Scan:
    """A SCIP scan as a REP 117 `Scan` in the sensor frame (beam at the centre of each cluster)."""
    values = reply.values
    steps = reply.start_step + reply.cluster * np.arange(len(values)) + 0.5 * (reply.cluster - 1)
    angles = (steps - afrt) * (2.0 * math.pi / ares)
    metres = values / 1000.0
    ranges = np.where(values > dmax_mm, np.inf, metres)
    ranges = np.where(values < 20, np.nan, ranges)
    ranges = np.where(values == 0, np.inf, ranges)
    ranges = np.where((values >= 20) & (values < dmin_mm), -np.inf, ranges)
    return Scan(stamp_s, frozen_array(angles), frozen_array(ranges), dmin_mm / 1000.0, dmax_mm / 1000.0)
