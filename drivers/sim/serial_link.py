"""The lab's robot over the real Open Interface path: CreateRobot <-> socket:// <-> SimCreateServer.

`slamdesk sim` drives through this link so the codec, the stream parser and the
odometry accumulation run on every simulated frame. The server runs in
lockstep with the simulation clock: each frame the link sends the drive command,
waits until the server has received it, advances the server by one frame (it
streams a sensor frame per 15 ms), and waits until the robot has parsed every
frame sent. Nothing depends on wall-clock timing, so a seed gives one result.
"""

from __future__ import annotations

import numpy as np

from core.records import OdomDelta
from drivers.create.robot import CreateRobot
from drivers.sim.create_server import SimCreateServer
from drivers.sim.kinematics import OdometryErrorProfile, SimRobotBody
from drivers.sim.world import World

SYNC_TIMEOUT_S = 5.0


class SerialLinkError(RuntimeError):
    pass


class SerialLink:
    def __init__(self, world: World, rng: np.random.Generator, profile: OdometryErrorProfile | None,
                 model: str = "create2") -> None:
        self._server = SimCreateServer(world, model=model, rng=rng, profile=profile, clock="lockstep").start()
        try:
            # Wall-clock safety timers make no sense in simulated time: the lockstep owner is the clock.
            self._robot = CreateRobot(self._server.url, model, dead_man_s=None, data_timeout_s=None,
                                      stamp_source="frames")
            self._robot.open(timeout_s=None)
            self._sync_commands()
            self._server.advance(0.015)  # the first stream frame completes the handshake
            self._sync_frames()
            self._robot.take_odometry()
        except Exception:
            self._server.close()
            raise

    @property
    def body(self) -> SimRobotBody:
        return self._server.body

    def drive(self, v_mps: float, omega_radps: float) -> None:
        self._robot.drive(v_mps, omega_radps)
        self._sync_commands()

    def advance(self, dt_s: float) -> OdomDelta:
        self._server.advance(dt_s)
        self._sync_frames()
        return self._robot.take_odometry()

    def close(self) -> None:
        try:
            self._robot.close()
        finally:
            self._server.close()

    def _sync_commands(self) -> None:
        if not self._server.wait_for_commands(self._robot.commands_sent, SYNC_TIMEOUT_S):
            raise SerialLinkError(f"simulated Create did not receive command {self._robot.commands_sent} "
                                  f"(got {self._server.commands_received})")

    def _sync_frames(self) -> None:
        if not self._robot.wait_for_frames(self._server.frames_sent, SYNC_TIMEOUT_S):
            raise SerialLinkError(f"robot parsed {self._robot.frames_received} of {self._server.frames_sent} "
                                  "stream frames from the simulated Create")
