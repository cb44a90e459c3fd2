"""Frame sources the worker can drive: the simulated lab (the hardware and replay sources follow the same protocol).

A source is created inside the worker thread (loading a world reads files)
and used only there. The simulated lab mounts the default simulated laser, as
`slamdesk sim --scan laser|merged` does (a 270-degree URG facing backwards at
0.30 m, 10 Hz), so the merged scan works in the window; its scans come with
the ticks that bring one and are ignored while `frontend.scan` is kinect.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from app.window.records import SourceInfo
from core.records import DepthFrame, OdomDelta, Pose2D, Scan, Truth, frozen_array
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.laser import SimLaserModel
from drivers.sim.world import World, load_world

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SourceTick:
    frame: DepthFrame
    odom: OdomDelta
    truth: Pose2D | None  # start frame
    record_truth: Truth | None = None  # world frame, as a session records it
    laser: Scan | None = None  # a laser scan (laser frame) on the ticks that bring one


class FrameSource(Protocol):
    frame_dt_s: float

    def info(self) -> SourceInfo: ...

    def tick(self, v_mps: float, omega_radps: float) -> SourceTick: ...

    def stop(self) -> None: ...

    def close(self) -> None: ...


class SimSource:
    """The simulated lab; one `tick` advances simulated time by one camera frame."""

    frame_dt_s = FRAME_DT_S

    def __init__(self, world_name: str = "lab", seed: int = 1, laser: SimLaserModel | None = None) -> None:
        self._world = load_world(world_name)
        # A laser does not change the robot's or the Kinect's noise (SimLab draws it from its own stream).
        self._lab = SimLab(self._world, seed, laser=laser if laser is not None else SimLaserModel())
        self._seed = seed
        self._origin = self._world.start  # the frame truth and walls are shown in: where SLAM started
        self._last_truth: Pose2D | None = None

    def info(self) -> SourceInfo:
        return SourceInfo(f"simulated {self._world.name} (seed {self._seed})", True,
                          self._lab.intrinsics, world_outline(self._world, self._origin), world=self._world.name)

    def tick(self, v_mps: float, omega_radps: float) -> SourceTick:
        tick = self._lab.tick(v_mps, omega_radps)
        self._last_truth = tick.truth.pose
        return SourceTick(tick.frame, tick.odom, tick.truth.pose.relative_to(self._origin), tick.truth, tick.laser)

    def restart_frame(self) -> None:
        """SLAM restarts here (a new backend): show truth and walls relative to the robot's pose now."""
        if self._last_truth is not None:
            self._origin = self._last_truth

    def stop(self) -> None:
        self._lab.link.drive(0.0, 0.0)

    def close(self) -> None:
        self._lab.close()


def world_outline(world: World, origin: Pose2D | None = None) -> NDArray[np.float64]:
    """Wall segments and leg circles in the frame of `origin` (default: the world's start pose)."""
    inv = (origin or world.start).inverse()
    c, s = np.cos(inv.yaw_rad), np.sin(inv.yaw_rad)
    rot = np.array([[c, -s], [s, c]])

    def to_start(xy: NDArray[np.float64]) -> NDArray[np.float64]:
        return xy @ rot.T + [inv.x_m, inv.y_m]  # type: ignore[no-any-return]

    seg = world.segments
    gap = np.full((len(seg.xy0), 2), np.nan)
    walls = np.stack([to_start(seg.xy0), to_start(seg.xy1), gap], axis=1).reshape(-1, 2)
    angles = np.linspace(0.0, 2.0 * np.pi, 13)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    legs = [to_start(c + r * ring) for c, r in zip(world.circles.center, world.circles.radius_m, strict=True)]
    parts = [walls] + [np.vstack([leg, [[np.nan, np.nan]]]) for leg in legs]
    return frozen_array(np.vstack(parts))  # type: ignore[no-any-return]
