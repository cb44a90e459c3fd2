"""Python's cycle collector runs on the GUI thread only while a window is open.

The collector runs in whichever thread happens to allocate when a threshold
is crossed: with the SLAM worker and the file pool allocating all the time,
that is rarely the GUI thread. Collecting a cycle that holds Qt objects (a
closed dialog, a replaced source's objects) there makes shiboken hand their
deletion to the GUI thread while the other thread goes on destroying the rest:
the two deadlock on Qt's and Python's locks (seen as a window that froze while
a log was read). So while a window is open automatic collection is off, and a
timer on the GUI thread collects by the same thresholds (pyqtgraph's
GarbageCollector recipe); the last window to close collects once more and
turns automatic collection back on.
"""

from __future__ import annotations

import gc

from PySide6.QtCore import QObject, QTimer

INTERVAL_MS = 500


class GuiThreadCollector(QObject):
    """Collects cyclic garbage on the thread it lives on (the GUI thread), by gc's own thresholds."""

    _open = 0  # collectors installed and not yet stopped: automatic collection stays off while any is
    _was_enabled = True

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        if GuiThreadCollector._open == 0:
            GuiThreadCollector._was_enabled = gc.isenabled()
            gc.disable()
        GuiThreadCollector._open += 1
        self._running = True
        self._timer = QTimer(self)
        self._timer.setInterval(INTERVAL_MS)
        self._timer.timeout.connect(self.check)
        self._timer.start()

    def check(self) -> None:
        """Collect the generations whose counts passed their thresholds, youngest first."""
        counts, thresholds = gc.get_count(), gc.get_threshold()
        for generation in range(3):
            if counts[generation] <= thresholds[generation]:
                break
            gc.collect(generation)

    def stop(self) -> None:
        """This window is closing: the last one collects what is left and gives collection back to gc."""
        if not self._running:
            return
        self._running = False
        self._timer.stop()
        GuiThreadCollector._open -= 1
        if GuiThreadCollector._open == 0:
            gc.collect()
            if GuiThreadCollector._was_enabled:
                gc.enable()
