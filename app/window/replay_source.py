"""A recorded session as a window source: the same `tick` as the simulator, commands ignored.

Ground truth (if the session has it) is shown relative to the first frame's
truth, which is where SLAM starts. `seek` restarts from a time; the worker
then restarts SLAM from that frame (a map cannot be rebuilt backwards).
"""

from __future__ import annotations

from pathlib import Path

from app.window.records import SourceInfo
from app.window.source import SourceTick
from core.records import Pose2D
from drivers.session import SessionSource


class ReplaySource:
    def __init__(self, path: Path, start_s: float = 0.0) -> None:
        self._session = SessionSource(path, start_s)
        self.frame_dt_s = self._session.frame_dt_s
        self._truth_origin: Pose2D | None = None

    @property
    def duration_s(self) -> float:
        return self._session.duration_s

    @property
    def position_s(self) -> float:
        return self._session.position_s

    def info(self) -> SourceInfo:
        reader = self._session.reader
        return SourceInfo(f"replay {reader.path.name} ({reader.source})", False, reader.intrinsics, None,
                          self.duration_s)

    def tick(self, v_mps: float = 0.0, omega_radps: float = 0.0) -> SourceTick:
        item = self._session.tick()  # EndOfSessionError (an EOFError) after the last frame
        truth = None
        if item.truth is not None:
            if self._truth_origin is None:
                self._truth_origin = item.truth
            truth = item.truth.relative_to(self._truth_origin)
        return SourceTick(item.frame, item.odom, truth, item.truth_record)

    def seek(self, session_s: float) -> None:
        self._session.seek(session_s)
        self._truth_origin = None  # SLAM restarts here, so does the truth's frame

    def stop(self) -> None:
        """A replay has no motors."""

    def close(self) -> None:
        self._session.close()
