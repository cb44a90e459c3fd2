"""A recorded session as a window source: the same `tick` as the simulator, commands ignored.

Ground truth (if the session has it) is shown relative to the first frame's
truth, which is where SLAM starts. `seek` restarts from a time; the worker
then restarts SLAM from that frame (a map cannot be rebuilt backwards).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from app.window.records import SourceInfo
from app.window.source import SourceTick, world_outline
from core.records import Pose2D
from drivers.session import SessionSource
from drivers.sim.world import available_worlds, load_world

log = logging.getLogger(__name__)


class ReplaySource:
    def __init__(self, path: Path, start_s: float = 0.0) -> None:
        self._session = SessionSource(path, start_s)
        self.frame_dt_s = self._session.frame_dt_s
        self._truth_origin = self._first_truth(start_s)

    @property
    def duration_s(self) -> float:
        return self._session.duration_s

    @property
    def position_s(self) -> float:
        return self._session.position_s

    def info(self) -> SourceInfo:
        reader = self._session.reader
        world = reader.metadata.get("world")
        world = world if isinstance(world, str) else None
        return SourceInfo(f"replay {reader.path.name} ({reader.source})", False, reader.intrinsics,
                          self._outline(world), self.duration_s, world)

    def _first_truth(self, start_s: float) -> Pose2D | None:
        """Where SLAM starts in the truth's world frame: the first replayed frame's truth."""
        frames = self._session.reader.frames(start_s)
        try:
            first = next(frames, None)
        finally:
            frames.close()
        return None if first is None else first.truth

    def _outline(self, world: str | None) -> NDArray[np.float64] | None:
        if world is None or self._truth_origin is None or world not in available_worlds():
            return None
        try:
            return world_outline(load_world(world), self._truth_origin)
        except (OSError, ValueError) as error:  # a world file that changed since: no walls, not an error
            log.warning("no walls for %s: %s", world, error)
            return None

    def tick(self, v_mps: float = 0.0, omega_radps: float = 0.0) -> SourceTick:
        item = self._session.tick()  # EndOfSessionError (an EOFError) after the last frame
        truth = None
        if item.truth is not None:
            if self._truth_origin is None:
                self._truth_origin = item.truth
            truth = item.truth.relative_to(self._truth_origin)
        return SourceTick(item.frame, item.odom, truth, item.truth_record, item.laser)  # /scan, if recorded

    def seek(self, session_s: float) -> None:
        self._session.seek(session_s)
        self._truth_origin = self._first_truth(session_s)  # SLAM restarts here, so does the truth's frame

    def stop(self) -> None:
        """A replay has no motors."""

    def close(self) -> None:
        self._session.close()
