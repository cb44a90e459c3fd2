"""The redraw clock: each view draws the latest result about 30 times a second, one view per timer tick.

The three plots are updated on staggered 10 ms ticks (each tick the next of
depth, slice and map that has not drawn the newest frame) instead of all at
once: Qt then paints them in three short passes and the GUI thread returns
to its event loop in between. Drawing all three at once made one 12-15 ms
block of CPU per frame, which on a loaded two-core machine (the worker
thread wants the same GIL) became 50-90 ms without events: the stalls that
app/benchmarks/gui.py measured. A view draws only when the model has a frame
it has not drawn yet, so a paused or slow source costs nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer, Signal

from app.window.model import SessionModel

FRAME_MS = 30  # about 30 Hz per view; a hair faster than 30 fps frames so the two clocks do not beat


class Redrawer(QObject):
    redrawn = Signal()  # after the map (the last view of a round) was drawn

    def __init__(self, model: SessionModel, views: dict[str, Callable[[], None]],
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._model = model
        self._views = views  # drawn in this order; the last one counts as the redraw
        self._names = list(views)
        self._drawn = dict.fromkeys(self._names, -1)
        self._next = 0
        self.redraws = 0
        self._times: list[float] = []
        self._timer = QTimer(self)
        self._timer.setInterval(max(1, FRAME_MS // len(views)))
        self._timer.timeout.connect(self._tick)
        self._timer.start()

    def stop(self) -> None:
        self._timer.stop()

    def fps(self) -> float:
        return float(len(self._times))

    def draw_all(self) -> None:
        """Every view now (a screenshot wants the newest frame everywhere)."""
        for name in self._names:
            self._draw(name)

    def _tick(self) -> None:
        """Draw the next view (in turn) that has not drawn the latest frame: one view per tick at most."""
        count = len(self._names)
        for offset in range(count):
            name = self._names[(self._next + offset) % count]
            if self._draw(name):
                self._next = (self._next + offset + 1) % count
                return

    def _draw(self, name: str) -> bool:
        if self._model.latest is None or self._drawn[name] == self._model.version:
            return False
        self._drawn[name] = self._model.version
        self._views[name]()
        if name == self._names[-1]:
            self.redraws += 1
            now = time.perf_counter()
            self._times = [t for t in self._times if now - t < 1.0] + [now]
            self.redrawn.emit()
        return True
