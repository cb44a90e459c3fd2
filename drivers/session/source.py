"""SessionSource: a recorded session behind the same tick() interface as the live sources.

The worker calls `tick(v, omega)` once per frame period for the simulator or a
robot; a replay ignores the command (a recording cannot be steered) and hands
out the next recorded frame. `seek` jumps to a time, as a scrub bar does.
"""

from __future__ import annotations

import statistics
from collections.abc import Generator
from contextlib import closing
from itertools import islice
from pathlib import Path

from drivers.session.reader import SessionFrame, SessionReader


class EndOfSessionError(EOFError):
    """The replay has handed out its last frame."""


class SessionSource:
    def __init__(self, path: str | Path, start_s: float = 0.0) -> None:
        self.reader = SessionReader(path)
        self.frame_dt_s = self._frame_period()
        self._frames: Generator[SessionFrame, None, None] = self.reader.frames(start_s)
        self.position_s = start_s

    @property
    def duration_s(self) -> float:
        return self.reader.duration_s

    def tick(self, v_mps: float = 0.0, omega_radps: float = 0.0) -> SessionFrame:
        """The next recorded frame; raises EndOfSessionError after the last one."""
        item = next(self._frames, None)
        if item is None:
            raise EndOfSessionError(f"{self.reader.path.name}: end of session at {self.position_s:.2f} s")
        self.position_s = item.frame.stamp_s - self.reader.start_stamp_s
        return item

    def seek(self, session_s: float) -> None:
        """Continue from the first frame at or after `session_s` seconds into the session."""
        self._close_frames()
        self._frames = self.reader.frames(session_s)
        self.position_s = session_s

    def stop(self) -> None:
        """Nothing moves in a replay; kept so the worker can treat every source alike."""

    def close(self) -> None:
        self._close_frames()
        self.reader.close()

    def _close_frames(self) -> None:
        self._frames.close()  # stops the reader's prefetch thread

    def _frame_period(self) -> float:
        with closing(self.reader.frames()) as frames:
            stamps = [f.frame.stamp_s for f in islice(frames, 16)]
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False) if b > a]
        return statistics.median(gaps) if gaps else 1.0 / 30.0
