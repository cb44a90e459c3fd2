"""The real robot: a Create over serial, a Kinect backend and optionally a laser, behind the FrameSource protocol.

A camera that stops delivering raises out of `tick()` (KinectStalled within
half a second); the worker then stops the robot and shows the error. The laser
(Hokuyo URG or RPLIDAR A1, `drivers.laser`) is opened on its own port when the
connect dialog names one: a port that does not open, or a device that does not
answer as that scanner, fails the connection with a message naming the laser
and the port. While running, each tick takes the newest scan the laser's
reader thread has queued (none on most ticks: a URG scans at 10 Hz, the
camera at 30 Hz); a lost link or a laser silent for `LASER_STALL_S` stops the
robot and raises, like a stalled camera.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

from app.window.records import SourceInfo
from app.window.source import SourceTick
from core.records import OdomDelta, Scan
from drivers.create.robot import CreateRobot
from drivers.kinect.source import KinectSource
from drivers.laser import LaserError, LaserSource, LaserTimeout, LaserUnavailable, RplidarLaser, UrgLaser

FRAME_DT_S = 1.0 / 30.0
LASER_STALL_S = 2.0  # a laser with no scan for this long has failed (the driver restarts its stream after 1 s)
LASER_NAMES = {"urg": "Hokuyo URG", "rplidar": "RPLIDAR A1"}


class Robot(Protocol):
    def drive(self, v_mps: float, omega_radps: float) -> bool: ...

    def stop(self) -> bool: ...

    def take_odometry(self) -> OdomDelta: ...

    def close(self) -> None: ...


def laser_for(model: str, port: str) -> LaserSource:
    """The driver for a connect-dialog laser choice ("urg" or "rplidar") on a port or pyserial URL."""
    if model in LASER_NAMES and not port.strip():
        raise LaserUnavailable(f"{LASER_NAMES[model]}: no port chosen; pick the laser's port in File > Connect")
    if model == "urg":
        return UrgLaser(port)
    if model == "rplidar":
        return RplidarLaser(port)
    raise ValueError(f"unknown laser {model!r} (urg or rplidar)")


def open_laser(laser: LaserSource, name: str) -> LaserSource:
    """Open a laser; a failure is a LaserUnavailable that names the scanner, its port and what to check."""
    try:
        return laser.open()
    except LaserError as error:
        raise LaserUnavailable(f"{name} on {laser.port}: {error}. Check the laser's port, cable and power, "
                               "or choose No laser in File > Connect.") from error


class HardwareSource:
    frame_dt_s = FRAME_DT_S

    def __init__(self, port: str, kinect: KinectSource, model: str = "create2", robot: Robot | None = None,
                 laser: LaserSource | None = None, laser_name: str = "laser",
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._kinect = kinect.open()
        self._laser: LaserSource | None = None
        try:
            self._robot: Robot = robot if robot is not None else CreateRobot(port, model).open()
        except BaseException:
            self._kinect.close()
            raise
        try:
            self._laser = open_laser(laser, laser_name) if laser is not None else None
        except BaseException:
            self._release()
            raise
        self._port = port
        self._laser_name = laser_name
        self._clock = clock
        self._last_scan_s = clock()

    def info(self) -> SourceInfo:
        laser = f" + {self._laser_name} on {self._laser.port}" if self._laser is not None else ""
        return SourceInfo(f"Create on {self._port} + Kinect ({self._kinect.name}){laser}", False,
                          self._kinect.intrinsics)

    def tick(self, v_mps: float, omega_radps: float) -> SourceTick:
        robot = self._robot
        robot.drive(v_mps, omega_radps)
        try:
            frame = self._kinect.read()  # raises KinectStalled within the stall time of the camera going quiet
            scan = self._newest_scan()
        except BaseException:
            robot.stop()  # whatever the failure, the robot stops first
            raise
        return SourceTick(frame, robot.take_odometry(), None, laser=scan)

    def _newest_scan(self) -> Scan | None:
        """The newest queued laser scan (older ones are dropped: one scan per frame), or None this tick."""
        laser = self._laser
        if laser is None:
            return None
        scan = None
        while True:
            try:
                scan = laser.read(timeout_s=0.0)
            except LaserTimeout:  # nothing queued just now; LaserLinkLost and the rest propagate
                break
        now = self._clock()
        if scan is not None:
            self._last_scan_s = now
        elif now - self._last_scan_s > LASER_STALL_S:
            raise LaserTimeout(f"no scan from the {self._laser_name} on {laser.port} for {LASER_STALL_S:g} s "
                               "(unplugged, or its motor stopped?)")
        return scan

    def stop(self) -> None:
        self._robot.stop()

    def close(self) -> None:
        self._release()

    def _release(self) -> None:
        """Stop and close the robot, then the laser and the camera; each is closed even if another fails."""
        try:
            self._robot.stop()
            self._robot.close()
        finally:
            try:
                if self._laser is not None:
                    self._laser.close()
            finally:
                self._kinect.close()
