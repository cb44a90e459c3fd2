"""The status bar: source, link state, frame rate, SLAM step time, landmarks, last warning."""

from __future__ import annotations

import math
import time

from PySide6.QtWidgets import QLabel, QSizePolicy, QStatusBar, QWidget

from app.window.records import FrameUpdate, Link

REFRESH_S = 0.2
LINK_COLOURS = {Link.RUNNING: "#2e9d4a", Link.CONNECTING: "#c9a100", Link.PAUSED: "#c9a100", Link.ENDED: "#24527a",
                Link.ERROR: "#d02020", Link.CLOSED: "#777777"}


PEOPLE_METHODS = {"sdk": "player index", "segment": "depth segmentation", "off": "not blanked"}


def people_label(method: str) -> str:
    """Which way people are being found, as the issue asks the window to show."""
    return f"people: {PEOPLE_METHODS.get(method, method)}"


def landmark_count(spikes: int, lines: int) -> str:
    return f"landmarks {spikes} + {lines} line{'' if lines == 1 else 's'}"


class StatusBar(QStatusBar):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.source = QLabel("no source")
        self.link = QLabel()
        self.rate = QLabel("– fps")
        self.step_time = QLabel("step – ms")
        self.landmarks = QLabel(landmark_count(0, 0))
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
        for label in (self.source, self.link, self.rate, self.step_time, self.landmarks, self.people, self.command):
            self.addPermanentWidget(label)
        self.addWidget(self.warning, 1)
        self.set_link(Link.CLOSED)
        self._shown_at = -math.inf

    def set_source(self, name: str) -> None:
        self.source.setText(f"Source: {name}")

    def set_link(self, state: str) -> None:
        colour = LINK_COLOURS.get(state, "#777777")
        self.link.setText(f"Link: {state}")
        self.link.setStyleSheet(f"color: white; background: {colour}; padding: 0 6px; border-radius: 3px;")

    def set_warning(self, text: str) -> None:
        self.warning.setText(f"⚠ {time.strftime('%H:%M:%S')} {text}")
        self.warning.setToolTip(text)
        self.warning.setToolTip(text)

    def show_update(self, update: FrameUpdate, gui_fps: float, force: bool = False) -> None:
        """Refresh the numbers, at most every `REFRESH_S`: text nobody can read at 30 Hz still costs layout."""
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
