"""Replay pacing: session time to wall time at a chosen speed, with pause and seek.

Pure bookkeeping with an injected clock, so the window can ask "how long until
the frame stamped t is due?" from a timer without sleeping, and tests can
drive it with a fake clock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Protocol

DUE_WITHIN_S = 1e-4  # closer than this is due: no sleeping for rounding residue


class Stamped(Protocol):
    @property
    def frame(self) -> _HasStamp: ...


class _HasStamp(Protocol):
    @property
    def stamp_s(self) -> float: ...


class ReplayClock:
    """Where a replay is in session time; `speed` 1.0 is real time, 0 or less is not allowed (use pause)."""

    def __init__(self, speed: float = 1.0, now: Callable[[], float] = time.monotonic) -> None:
        self._now = now
        self._speed = _checked(speed)
        self._anchor_session_s = 0.0
        self._anchor_wall_s = now()
        self._paused = False

    @property
    def speed(self) -> float:
        return self._speed

    @property
    def paused(self) -> bool:
        return self._paused

    def position_s(self) -> float:
        """The session time that is due now."""
        if self._paused:
            return self._anchor_session_s
        return self._anchor_session_s + (self._now() - self._anchor_wall_s) * self._speed

    def due_in_s(self, session_s: float) -> float:
        """Wall seconds until `session_s` is due (0 or less: it is due; inf while paused and ahead)."""
        ahead = session_s - self.position_s()
        if self._paused:
            return math.inf if ahead > 0 else 0.0
        return ahead / self._speed

    def seek(self, session_s: float) -> None:
        """Continue from `session_s` (e.g. the stamp of the first frame after a scrub)."""
        self._anchor_session_s = session_s
        self._anchor_wall_s = self._now()

    def set_speed(self, speed: float) -> None:
        self.seek(self.position_s())
        self._speed = _checked(speed)

    def pause(self) -> None:
        if not self._paused:
            self.seek(self.position_s())
            self._paused = True

    def resume(self) -> None:
        if self._paused:
            self._paused = False
            self.seek(self._anchor_session_s)


def paced(items: Iterable[Stamped], clock: ReplayClock, sleep: Callable[[float], None] = time.sleep,
          ) -> Iterator[Stamped]:
    """Yield items no earlier than their frame stamps fall due on `clock` (for headless or worker threads)."""
    first = True
    for item in items:
        stamp = item.frame.stamp_s
        if first:
            clock.seek(stamp)
            first = False
        wait = clock.due_in_s(stamp)
        while wait > DUE_WITHIN_S:
            sleep(min(wait, 0.1))  # short naps so a pause or speed change is noticed
            wait = clock.due_in_s(stamp)
        yield item


def _checked(speed: float) -> float:
    if not math.isfinite(speed) or speed <= 0:
        raise ValueError(f"replay speed {speed!r}: expected a positive number")
    return float(speed)
