"""Forwards log records from any thread to the window (status bar and log dock) by signal."""

from __future__ import annotations

import contextlib
import logging

from PySide6.QtCore import QObject, Signal


class LogEmitter(QObject):
    record = Signal(int, str)  # level, formatted message


class QtLogHandler(logging.Handler):
    """A logging handler whose `emitter` lives on the GUI thread; emit() is queued from others."""

    def __init__(self, level: int = logging.INFO) -> None:
        super().__init__(level)
        self.emitter = LogEmitter()
        self.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s", "%H:%M:%S"))

    def emit(self, record: logging.LogRecord) -> None:
        with contextlib.suppress(RuntimeError):  # the window is gone: nowhere to show it
            self.emitter.record.emit(record.levelno, self.format(record))
