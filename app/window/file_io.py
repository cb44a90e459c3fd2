"""File reads and writes on the Qt thread pool, so the GUI thread never blocks on a disk."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal, Slot

log = logging.getLogger(__name__)


class _Relay(QObject):
    """Lives on the GUI thread: its slots receive the pool thread's signals queued."""

    done = Signal(object)
    failed = Signal(str)
    progress = Signal(str)

    def __init__(self, on_done: Callable[[Any], None], on_failed: Callable[[str], None],
                 on_progress: Callable[[str], None] | None = None) -> None:
        super().__init__()
        self._on_done_cb, self._on_failed_cb = on_done, on_failed
        self.done.connect(self._deliver_done)
        self.failed.connect(self._deliver_failed)
        if on_progress is not None:
            self.progress.connect(on_progress)

    @Slot(object)
    def _deliver_done(self, value: object) -> None:
        _pending.discard(self)
        self._on_done_cb(value)

    @Slot(str)
    def _deliver_failed(self, text: str) -> None:
        _pending.discard(self)
        self._on_failed_cb(text)


class _Job(QRunnable):
    def __init__(self, work: Callable[[], Any], relay: _Relay) -> None:
        super().__init__()
        self._work = work
        self._relay = relay

    def run(self) -> None:
        try:
            value = self._work()
        except (OSError, ValueError) as error:  # bad file or bad contents: a reason, not a crash
            log.warning("%s", error)
            self._relay.failed.emit(str(error))
            return
        self._relay.done.emit(value)


_pending: set[_Relay] = set()  # keeps each job's relay alive until it reports


def run_in_pool(work: Callable[[], Any], on_done: Callable[[Any], None],
                on_failed: Callable[[str], None]) -> None:
    """Run `work` on the global pool; the callbacks run on the GUI thread."""
    relay = _Relay(on_done, on_failed)
    _pending.add(relay)
    QThreadPool.globalInstance().start(_Job(work, relay))


def run_with_progress(work: Callable[[Callable[[str], None]], Any], on_done: Callable[[Any], None],
                      on_failed: Callable[[str], None], on_progress: Callable[[str], None]) -> None:
    """`run_in_pool` for work that reports how far it got: `work(report)`; `on_progress(text)` runs on the GUI
    thread. To cancel, `report` may raise a ValueError: it ends as `on_failed` with its text."""
    relay = _Relay(on_done, on_failed, on_progress)
    _pending.add(relay)
    QThreadPool.globalInstance().start(_Job(lambda: work(relay.progress.emit), relay))
