"""The status bar: source, link state, frame rate, SLAM step time, landmarks, last warning.

While a landmark log replays it also shows the map's landmark RMSE against
the surveyed landmarks (MRCLAM), the figure `slamdesk log` writes to
metrics.json, or "n/a" for a log without a survey (Victoria Park).
"""

from __future__ import annotations

import math
import time

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QPainter, QPaintEvent
from PySide6.QtWidgets import QLabel, QSizePolicy, QStatusBar, QWidget

from app.window.landmark_log import LandmarkLogUpdate
from app.window.records import FrameUpdate, Link

REFRESH_S = 0.2
LINK_COLOURS = {Link.RUNNING: "#2e9d4a", Link.CONNECTING: "#c9a100", Link.PAUSED: "#c9a100", Link.ENDED: "#24527a",
                Link.ERROR: "#d02020", Link.CLOSED: "#777777"}


SOURCE_MIN_PX = 240  # a long source name (a landmark log's) is cut to fit rather than widening the window


class ElidedLabel(QLabel):
    """A label that shows as much of its text as fits, ending in "…" (the whole text stays its `text()`)."""

    def minimumSizeHint(self) -> QSize:  # noqa: N802 - Qt override
        hint = super().minimumSizeHint()
        return QSize(min(hint.width(), SOURCE_MIN_PX), hint.height())

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 - Qt override
        room = self.contentsRect()
        shown = self.fontMetrics().elidedText(self.text(), Qt.TextElideMode.ElideRight, room.width())
        QPainter(self).drawText(room, int(self.alignment()), shown)


PEOPLE_METHODS = {"sdk": "player index", "segment": "depth segmentation", "off": "not blanked"}


def people_label(method: str) -> str:
    """Which way people are being found, as the issue asks the window to show."""
    return f"people: {PEOPLE_METHODS.get(method, method)}"


def landmark_count(spikes: int, lines: int) -> str:
    return f"landmarks {spikes} + {lines} line{'' if lines == 1 else 's'}"


class StatusBar(QStatusBar):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.source = ElidedLabel("no source")
        self.link = QLabel()
        self.rate = QLabel("– fps")
        self.step_time = QLabel("step – ms")
        self.landmarks = QLabel(landmark_count(0, 0))
        self.score = QLabel("")  # a landmark log's landmark RMSE; hidden for other sources
        self.score.hide()
        self.people = QLabel(people_label("sdk"))
        self.command = QLabel("v 0.00 ω 0.00")
        self.warning = QLabel("")
        self.warning.setStyleSheet("color: #d08000;")
        # A long warning is cut off (the whole text is its tooltip and in View > Log), never widens the window.
        self.warning.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        widths = ((self.rate, 190), (self.step_time, 100), (self.landmarks, 170), (self.people, 150),
                  (self.command, 300))
        for label, width in widths:
            label.setMinimumWidth(width)  # fixed room: changing text must not relayout the bar 30 times a second
        for label in (self.source, self.link, self.rate, self.step_time, self.landmarks, self.score, self.people,
                      self.command):
            self.addPermanentWidget(label)
        self.addWidget(self.warning, 1)
        self.set_link(Link.CLOSED)
        self._shown_at = -math.inf

    def set_source(self, name: str) -> None:
        self.source.setText(f"Source: {name}")
        self.source.setToolTip(name)

    def set_link(self, state: str) -> None:
        colour = LINK_COLOURS.get(state, "#777777")
        self.link.setText(f"Link: {state}")
        self.link.setStyleSheet(f"color: white; background: {colour}; padding: 0 6px; border-radius: 3px;")

    def set_warning(self, text: str) -> None:
        self.warning.setText(f"⚠ {time.strftime('%H:%M:%S')} {text}")
        self.warning.setToolTip(text)
        self.warning.setToolTip(text)

    def show_score(self, text: str | None, details: str = "") -> None:
        """A landmark log's score (None: hide it, the source has none); set only when it changes. A landmark
        log has no depth image, so the people label gives way to it."""
        self.score.setVisible(text is not None)
        self.people.setVisible(text is None)
        if text is not None and (text, details) != (self.score.text(), self.score.toolTip()):
            self.score.setText(text)
            self.score.setToolTip(details)
            self.score.setMinimumWidth(self.score.sizeHint().width())  # the whole figure, never cut

    def show_update(self, update: FrameUpdate, gui_fps: float, force: bool = False) -> None:
        """Refresh the numbers, at most every `REFRESH_S`: text nobody can read at 30 Hz still costs layout.

        A landmark log's score is shown at once: it changes seldom, and the last one must stay."""
        if isinstance(update, LandmarkLogUpdate) and update.score is not None:
            self.show_score(update.score.text, update.score.details)
        now = time.perf_counter()
        if not force and now - self._shown_at < REFRESH_S:
            return
        self._shown_at = now
        result = update.result
        self.rate.setText(f"{update.frame_rate_hz:4.1f} fps (view {gui_fps:4.1f})")
        self.step_time.setText(f"step {result.timings_ms.get('pipeline_ms', float('nan')):5.1f} ms")
        self.landmarks.setText(landmark_count(len(result.landmarks), len(result.line_landmarks)))
        self.people.setText(people_label(result.people_method))
        v, omega = update.command
        self.command.setText(f"v {v:+.2f} m/s ω {omega:+.2f} rad/s  t {update.sim_time_s:6.1f} s")
