"""What the window remembers between redraws: the latest update and the trajectories.

Plain Python, no widgets: the views read it on the redraw timer, tests can
fill it directly. Trajectories are decimated (a point per centimetre moved or
per degree turned) so a long session stays cheap to draw.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from app.window.records import FrameUpdate, SourceInfo
from core.records import Pose2D


class Trajectory:
    """A growing (n, 2) array of positions with amortised appends."""

    def __init__(self, min_step_m: float = 0.01, min_turn_rad: float = math.radians(1.0)) -> None:
        self._xy = np.empty((256, 2))
        self._n = 0
        self._last: Pose2D | None = None
        self._min_step_m = min_step_m
        self._min_turn_rad = min_turn_rad

    def __len__(self) -> int:
        return self._n

    def append(self, pose: Pose2D) -> None:
        last = self._last
        if last is not None and math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m) < self._min_step_m \
                and abs(pose.yaw_rad - last.yaw_rad) < self._min_turn_rad:
            return
        if self._n == len(self._xy):
            self._xy = np.concatenate([self._xy, np.empty_like(self._xy)])
        self._xy[self._n] = (pose.x_m, pose.y_m)
        self._n += 1
        self._last = pose

    @property
    def xy(self) -> NDArray[np.float64]:
        return self._xy[: self._n]

    def clear(self) -> None:
        self._n = 0
        self._last = None


class SessionModel:
    def __init__(self) -> None:
        self.latest: FrameUpdate | None = None
        self.source: SourceInfo | None = None
        self.version = 0  # bumped by every accepted update; views redraw when it changes
        self.slam = Trajectory()
        self.odom = Trajectory()
        self.truth = Trajectory()
        self._stamped: list[tuple[float, Pose2D, Pose2D]] = []  # every frame, for the TUM export

    def accept(self, update: FrameUpdate) -> None:
        self.latest = update
        self.version += 1
        self._stamped.append((update.result.stamp_s, update.result.pose, update.result.odom_pose))
        self.slam.append(update.result.pose)
        self.odom.append(update.result.odom_pose)
        if update.truth is not None:
            self.truth.append(update.truth)

    def clear_trajectories(self) -> None:
        for trajectory in (self.slam, self.odom, self.truth):
            trajectory.clear()
        self._stamped = []
        self.version += 1

    def stamped_poses(self) -> tuple[list[float], list[Pose2D], list[Pose2D]]:
        """Stamps, SLAM poses and dead-reckoning poses of every frame since the last reset."""
        rows = list(self._stamped)
        return [r[0] for r in rows], [r[1] for r in rows], [r[2] for r in rows]

    def reset(self, source: SourceInfo | None = None) -> None:
        self.latest = None
        self.source = source
        self.clear_trajectories()
