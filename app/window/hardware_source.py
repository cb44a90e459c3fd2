"""The real robot: a Create over serial and a Kinect backend, behind the same FrameSource protocol as the simulator.

A camera that stops delivering raises out of `tick()` (KinectStalled within
half a second); the worker then stops the robot and shows the error.
"""

from __future__ import annotations

from typing import Protocol

from app.window.records import SourceInfo
from app.window.source import SourceTick
from core.records import OdomDelta
from drivers.create.robot import CreateRobot
from drivers.kinect.source import KinectSource

FRAME_DT_S = 1.0 / 30.0


class Robot(Protocol):
    def drive(self, v_mps: float, omega_radps: float) -> bool: ...

    def stop(self) -> bool: ...

    def take_odometry(self) -> OdomDelta: ...

    def close(self) -> None: ...


class HardwareSource:
    frame_dt_s = FRAME_DT_S

    def __init__(self, port: str, kinect: KinectSource, model: str = "create2", robot: Robot | None = None) -> None:
        self._kinect = kinect.open()
        try:
            self._robot: Robot = robot if robot is not None else CreateRobot(port, model).open()
        except BaseException:
            self._kinect.close()
            raise
        self._port = port

    def info(self) -> SourceInfo:
        return SourceInfo(f"Create on {self._port} + Kinect ({self._kinect.name})", False, self._kinect.intrinsics)

    def tick(self, v_mps: float, omega_radps: float) -> SourceTick:
        self._robot.drive(v_mps, omega_radps)
        try:
            frame = self._kinect.read()  # raises KinectStalled within the stall time of the camera going quiet
        except BaseException:
            self._robot.stop()  # whatever the failure, the robot stops first
            raise
        return SourceTick(frame, self._robot.take_odometry(), None)

    def stop(self) -> None:
        self._robot.stop()

    def close(self) -> None:
        try:
            self._robot.stop()
            self._robot.close()
        finally:
            self._kinect.close()
