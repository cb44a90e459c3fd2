"""The simulated lab: a world, a robot that takes (v, omega) commands, and a Kinect.

`SimLab.tick(v, omega)` advances simulated time by one camera frame (1/30 s)
and returns what the real sensors would have delivered: a depth frame, the
odometry measured over the frame, and the ground truth; with a laser mounted
(`SimLab(..., laser=SimLaserModel())`) also a laser scan at the laser's own rate
(10 Hz for the URG: every third frame, None in between), rendered at the
robot's true pose of that frame. The robot link is
either the real Open Interface path (`SerialLink`: CreateRobot talking to a
SimCreateServer over socket://) or, for unit tests of the core only, the
simulated body read directly (`DirectLink`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from core.records import DepthFrame, Intrinsics, OdomDelta, Pose2D, Scan, Truth
from drivers.sim.kinect import KinectModel, SimKinect
from drivers.sim.kinematics import CREATE2_WHEELBASE_M, OdometryErrorProfile, SimRobotBody
from drivers.sim.laser import SimLaserModel, render_scan
from drivers.sim.world import World

FRAME_DT_S = 1.0 / 30.0


@dataclass(frozen=True, slots=True)
class SimTick:
    frame: DepthFrame
    odom: OdomDelta
    truth: Truth
    laser: Scan | None = None  # a scan in the laser's frame on the frames the laser delivers one


class RobotLink(Protocol):
    """How the lab moves its robot and reads its odometry."""

    @property
    def body(self) -> SimRobotBody: ...

    def drive(self, v_mps: float, omega_radps: float) -> None: ...

    def advance(self, dt_s: float) -> OdomDelta: ...

    def close(self) -> None: ...


LinkFactory = Callable[[World, np.random.Generator, OdometryErrorProfile | None], RobotLink]


class DirectLink:
    """Reads the simulated encoders in-process, the way the Create 2 odometry does (no serial port)."""

    def __init__(self, world: World, rng: np.random.Generator, profile: OdometryErrorProfile | None,
                 nominal_wheelbase_m: float = CREATE2_WHEELBASE_M) -> None:
        body = SimRobotBody(world, world.start, rng, profile, wheelbase_m=nominal_wheelbase_m)
        self._body = body
        self._wheelbase_m = nominal_wheelbase_m
        self._left_m = body.measured_left_m
        self._right_m = body.measured_right_m

    @property
    def body(self) -> SimRobotBody:
        return self._body

    def drive(self, v_mps: float, omega_radps: float) -> None:
        self._body.set_twist(v_mps, omega_radps)

    def advance(self, dt_s: float) -> OdomDelta:
        steps = max(1, round(dt_s / 0.015))
        for _ in range(steps):
            self._body.step(dt_s / steps)
        d_left = self._body.measured_left_m - self._left_m
        d_right = self._body.measured_right_m - self._right_m
        self._left_m, self._right_m = self._body.measured_left_m, self._body.measured_right_m
        return OdomDelta.from_arc(self._body.time_s, 0.5 * (d_left + d_right), (d_right - d_left) / self._wheelbase_m)

    def close(self) -> None:
        self._body.set_twist(0.0, 0.0)


class SimLab:
    """A world with a robot and a Kinect, stepped one camera frame at a time."""

    def __init__(self, world: World, seed: int, link_factory: LinkFactory | None = None,
                 profile: OdometryErrorProfile | None = None, kinect: KinectModel | None = None,
                 laser: SimLaserModel | None = None) -> None:
        self.world = world
        rng = np.random.default_rng(seed)
        body_rng, camera_rng = rng.spawn(2)
        # A third child of the same seed: the body's and camera's streams are those of a lab without a laser.
        self._laser_rng = rng.spawn(1)[0]
        self.kinect = SimKinect(world, camera_rng, kinect)
        self.laser = laser
        self.link: RobotLink = (link_factory or DirectLink)(world, body_rng, profile)
        self.time_s = 0.0
        self.frames = 0
        self._laser_scans = 0
        self.bump_frames = 0  # frames in which the robot was pressed against something

    @property
    def intrinsics(self) -> Intrinsics:
        return self.kinect.intrinsics

    def tick(self, v_mps: float, omega_radps: float) -> SimTick:
        if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
            raise ValueError("drive command must be finite")
        self.link.drive(v_mps, omega_radps)
        odom = self.link.advance(FRAME_DT_S)
        self.time_s += FRAME_DT_S
        pose = self.link.body.pose
        if self.link.body.bump.left or self.link.body.bump.right:
            self.bump_frames += 1
        raw, _ = self.kinect.render(pose, self.time_s)
        frame = DepthFrame.from_sdk(self.time_s, raw)
        truth = Truth(self.time_s, pose, self.world.people_at(self.time_s))
        self.frames += 1
        scan = self._laser_scan(pose)
        return SimTick(frame, OdomDelta(self.time_s, odom.dx_m, odom.dy_m, odom.dyaw_rad), truth, scan)

    def _laser_scan(self, pose: Pose2D) -> Scan | None:
        """The laser's scan on the first frame at or after each of its scan times (the first on frame 1)."""
        if self.laser is None:
            return None
        due_frame = self._laser_scans * (1.0 / self.laser.scan_hz) / FRAME_DT_S
        if self.frames - 1 < due_frame - 1e-6:
            return None
        self._laser_scans += 1
        return render_scan(self.world, pose, self.time_s, self.laser, self._laser_rng)

    def close(self) -> None:
        self.link.close()
