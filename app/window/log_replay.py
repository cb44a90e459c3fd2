"""File > Open log: a recorded laser log replayed in the window like a session.

Installed into the main window once (`LogReplay(window)`). The log is read and
checked on the thread pool while the current source keeps running; only a log
that read cleanly replaces it, so a malformed one costs nothing but a message
box naming the file and line. A log replays with the replay bar (play, pause,
step, speed, seek, re-run) at its own timestamps; it has no depth image, so the
Depth dock says so and the Slice dock shows the laser scan. The backend
defaults to a scan matcher (Hector) if the EKF was chosen, and every beam
clears free space (`grid.beam_step` 1), the laser defaults of `slamdesk log`;
both are ordinary parameters the operator can change (a change re-runs the log).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QFileDialog, QMessageBox

from app.window.backend_features import find_menu
from app.window.file_io import run_in_pool
from app.window.log_source import LOG_FILTER, LogData, LogSource, is_session, read_replay
from app.window.records import SourceInfo
from app.window.replay_source import ReplaySource
from core.params import SlamParams

if TYPE_CHECKING:
    from app.window.main_window import MainWindow

log = logging.getLogger(__name__)
SHORTCUT = "Ctrl+Shift+L"
GRID_MARGIN_M = 10.0  # walls seen beyond the farthest point of the path
GRID_MAX_M = 60.0  # integrating a 60 m grid costs ~6 ms a scan, a 120 m one ~65 ms: the replay would crawl
LOG_BACKEND = "hector"  # what a log opens with when the EKF was chosen: the laser's own scan matcher
NO_DEPTH_TEXT = ("No depth in this log\n\nA laser log carries laser scans and odometry only:\n"
                 "the Slice dock shows the scan.")


def log_params(params: SlamParams, data: LogData) -> SlamParams:
    """The parameters a log opens with: a scan backend instead of the EKF, every laser beam clearing free space,
    and an EKF grid large enough for the log's path (the scan backends' maps grow by themselves)."""
    if params.frontend.backend == "ekf":
        params = params.with_value("frontend.backend", LOG_BACKEND)
    size = min(GRID_MAX_M, max(params.grid.size_m, float(math.ceil(2.0 * (data.reach_m + GRID_MARGIN_M)))))
    return params.with_value("grid.beam_step", 1).with_value("grid.size_m", size)


class LogReplay(QObject):
    """The Open log action, the background read, the error box, and the no-depth views of a log replay."""

    loaded = Signal(object)  # LogData, just opened
    load_failed = Signal(str)  # the reason, also shown in `error_box`

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self._window = window
        self._data: LogData | None = None
        self.error_box: QMessageBox | None = None
        self.action = QAction("Open &log for replay…", window)
        self.action.setShortcut(QKeySequence(SHORTCUT))
        self.action.setToolTip("Replay a recorded laser log (CARMEN .clf/.clf.bz2, Mines .dat, DP-SLAM .log)")
        self.action.triggered.connect(self.ask_open_log)
        window.addAction(self.action)  # the shortcut works while a dock has focus
        file_menu = find_menu(window, "File")
        if file_menu is not None:
            after = window.actions_by_name["replay"]
            actions = file_menu.actions()
            index = actions.index(after) if after in actions else -1
            before = actions[index + 1] if 0 <= index < len(actions) - 1 else None
            file_menu.insertAction(before, self.action)  # type: ignore[arg-type]
        window.actions_by_name["open_log"] = self.action
        window.session.opened.connect(self._on_opened)

    @property
    def active(self) -> bool:
        """Whether the window is replaying the log this object opened."""
        data = self._data
        return data is not None and self._window.replay_path == data.path

    # --- opening ------------------------------------------------------------------------
    def ask_open_log(self) -> None:
        window = self._window
        start = str(window.settings.value("files/logs_dir", str(Path.home())))
        name, _ = QFileDialog.getOpenFileName(window, "Open log for replay", start, LOG_FILTER)
        if not name:
            return
        path = Path(name)
        window.settings.setValue("files/logs_dir", str(path.parent))
        if is_session(path):
            window.open_session(path)
        else:
            self.open_log(path)

    def open_log(self, path: Path) -> None:
        """Read `path` in the background; the replay starts when it has read cleanly."""
        path = Path(path)
        self._window.status.set_warning(f"reading {path.name}…")
        run_in_pool(lambda: read_replay(path), self._loaded, lambda text: self._failed(path, text))

    def _loaded(self, data: LogData | Path) -> None:
        window = self._window
        if isinstance(data, Path):  # a session after all (an MCAP file by another name)
            window.open_replay(lambda: ReplaySource(data), data)
            return
        window.disconnect_source()  # the current source stops only now that the log has read cleanly
        window.replay_path = None  # so the backend change below re-runs nothing: the log opens next
        params = window.params.params
        wanted = log_params(params, data)
        if wanted != params:
            window.params.apply(wanted)
        self._data = data
        self._start(data)
        skipped = f", {data.skipped_lines} bad lines skipped" if data.skipped_lines else ""
        self._say(f"replaying {data.path.name} ({len(data.steps)} scans{skipped})")
        self.loaded.emit(data)

    def _start(self, data: LogData) -> None:
        self._window.open_replay(lambda: LogSource(data), data.path)

    def _say(self, text: str) -> None:
        backend = self._window.params.params.frontend.backend
        text += f", backend {backend}"
        if backend == "ekf":
            text += " (spikes from the laser scan; a log gives no lines)"
        log.info("%s", text)
        self._window.status.set_warning(text)

    def rerun(self) -> bool:
        """Replay the open log again from its start (a backend change, Re-run); False if no log is open."""
        if not self.active or self._data is None:
            return False
        self._start(self._data)
        self._say(f"re-running {self._data.path.name}")
        return True

    def _failed(self, path: Path, text: str) -> None:
        log.warning("cannot open log %s: %s", path, text)
        self._window.status.set_warning(f"cannot open log {path.name}")
        box = QMessageBox(QMessageBox.Icon.Warning, "Cannot open log",
                          f"SlamDesk cannot replay {path.name}.\n\n{text}", QMessageBox.StandardButton.Ok,
                          self._window)
        box.setInformativeText("Nothing was changed: the window keeps what it was showing.")
        box.open()  # window-modal but not blocking: the worker keeps running behind it
        self.error_box = box
        self.load_failed.emit(text)

    # --- the views ----------------------------------------------------------------------
    def _on_opened(self, _info: SourceInfo) -> None:
        window, data = self._window, self._data
        if not self.active or data is None:
            self._data = None  # another source replaced the log: let its scans go
            window.depth_view.show_depth()
            return
        window.depth_view.show_no_depth(NO_DEPTH_TEXT)
        low, high, reach = data.field_of_view()
        window.slice_plot.set_scan_view(low, high, reach)
