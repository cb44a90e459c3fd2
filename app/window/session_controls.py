"""Recording and replay controls: the record button's live status and the replay bar.

Both only show state and forward intent through `Session`; the worker owns
the recorder and the replay source.
"""

from __future__ import annotations

import math

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from app.window.recording import RecordingStatus
from app.window.session import Session

RECORD_STYLE = ("QToolButton { padding: 6px 10px; border-radius: 4px; } "
                "QToolButton:checked { background: #8b1a1a; color: white; font-weight: bold; }")
SPEEDS = (("0.25×", 0.25), ("0.5×", 0.5), ("1×", 1.0), ("2×", 2.0), ("4×", 4.0), ("8×", 8.0),
          ("fastest", math.inf))  # as fast as possible
SLIDER_STEPS_PER_S = 10


def clock_text(seconds: float) -> str:
    minutes, rest = divmod(max(0, int(seconds)), 60)
    return f"{minutes}:{rest:02d}"


def recording_text(status: RecordingStatus) -> str:
    if status.error:
        return f"● Recording failed: {status.error}"
    size = f"{status.bytes_written / 1e6:.1f} MB"
    if not status.active:
        return f"● Record (last: {status.path.name}, {size})"
    return f"● REC {clock_text(status.elapsed_s)}  {size}  {status.dropped_frames} dropped"


class RecordButton(QToolButton):
    """Checked while recording; its text is the recording's elapsed time, size and dropped frames."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setCheckable(True)
        self.setText("● Record")
        self.setToolTip("Record the session to an MCAP file (File > Record)")
        self.setStyleSheet(RECORD_STYLE)
        self.setFocusPolicy(Qt.FocusPolicy.NoFocus)

    def show_status(self, status: RecordingStatus) -> None:
        self.setText(recording_text(status))
        self.setToolTip(str(status.path))

    def show_on(self, on: bool, action: QAction) -> None:
        """Check or uncheck the button and its menu action without asking for a file again."""
        for control in (self, action):
            control.blockSignals(True)
            control.setChecked(on)
            control.blockSignals(False)


class ReplayBar(QWidget):
    """Play/pause, step, speed, a timeline to seek with, and re-run from the start."""

    play_toggled = Signal(bool)  # True: playing
    step_requested = Signal()
    speed_changed = Signal(float)
    seek_requested = Signal(float)
    rerun_requested = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.play = QPushButton("❚❚ Pause")
        self.play.setCheckable(True)
        self.play.setChecked(True)
        self.play.toggled.connect(self._play_toggled)
        self.step = QPushButton("Step ▸|")
        self.step.clicked.connect(self.step_requested)
        self.speed = QComboBox()
        for text, value in SPEEDS:
            self.speed.addItem(text, value)
        self.speed.setCurrentIndex(2)
        self.speed.setToolTip("Replay speed; \"fastest\" replays as fast as the pipeline runs")
        self.speed.currentIndexChanged.connect(lambda i: self.speed_changed.emit(float(self.speed.itemData(i))))
        self.timeline = QSlider(Qt.Orientation.Horizontal)
        self.timeline.sliderReleased.connect(lambda: self.seek_requested.emit(self.timeline.value()
                                                                              / SLIDER_STEPS_PER_S))
        self.time = QLabel("0:00 / 0:00")
        self.rerun = QPushButton("Re-run from start")
        self.rerun.setToolTip("Replay from the beginning with the current parameters")
        self.rerun.clicked.connect(self.rerun_requested)
        for widget in (self.play, self.step, self.speed, self.rerun):
            widget.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        # Two rows: the buttons, then the timeline across the whole map width (the map is narrow).
        buttons = QHBoxLayout()
        for part in (self.play, self.step, QLabel("Speed"), self.speed):
            buttons.addWidget(part)
        buttons.addStretch(1)
        buttons.addWidget(self.rerun)
        track = QHBoxLayout()
        track.addWidget(self.timeline, 1)
        track.addWidget(self.time)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.setSpacing(2)
        layout.addLayout(buttons)
        layout.addLayout(track)
        self._duration_s = 0.0
        self.step.setEnabled(False)

    def attach(self, session: Session) -> None:
        self.play_toggled.connect(lambda playing: session.send_paused(not playing))
        self.step_requested.connect(session.send_step)
        self.speed_changed.connect(session.send_speed)
        self.seek_requested.connect(session.send_seek)

    def start(self) -> None:
        """A replay (re)starts playing from the beginning."""
        self.play.setChecked(True)
        self.timeline.setValue(0)
        self.show()

    def set_duration(self, duration_s: float) -> None:
        self._duration_s = duration_s
        self.timeline.setRange(0, max(1, round(duration_s * SLIDER_STEPS_PER_S)))
        self.time.setText(f"{clock_text(self.timeline.value() / SLIDER_STEPS_PER_S)} / {clock_text(duration_s)}")

    def show_position(self, position_s: float) -> None:
        if not self.timeline.isSliderDown():  # the operator is dragging: do not pull the handle away
            self.timeline.setValue(round(position_s * SLIDER_STEPS_PER_S))
        self.time.setText(f"{clock_text(position_s)} / {clock_text(self._duration_s)}")

    def ended(self) -> None:
        self.play.blockSignals(True)
        self.play.setChecked(False)
        self.play.setText("▶ Play")
        self.play.blockSignals(False)
        self.step.setEnabled(False)

    def _play_toggled(self, playing: bool) -> None:
        self.play.setText("❚❚ Pause" if playing else "▶ Play")
        self.step.setEnabled(not playing)
        self.play_toggled.emit(playing)
