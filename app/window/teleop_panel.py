"""Drive buttons and the speed slider; keys are handled by `keys.TeleopKeys`."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGridLayout, QLabel, QPushButton, QSlider, QVBoxLayout, QWidget

from app.window.teleop import TeleopController

BUTTONS = (("forward", "▲ Forward", 0, 1), ("left", "◀ Left", 1, 0), ("right", "Right ▶", 1, 2),
           ("back", "▼ Back", 2, 1))


class TeleopPanel(QWidget):
    def __init__(self, controller: TeleopController, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.controller = controller
        self.buttons: dict[str, QPushButton] = {}
        grid = QGridLayout()
        for direction, text, row, col in BUTTONS:
            button = QPushButton(text)
            button.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # keys stay with the teleop key filter
            button.setAutoRepeat(False)
            button.pressed.connect(lambda d=direction: controller.press(d))
            button.released.connect(lambda d=direction: controller.release(d))
            grid.addWidget(button, row, col)
            self.buttons[direction] = button
        self.stop_button = QPushButton("■ Stop")
        self.stop_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.stop_button.clicked.connect(controller.stop)
        grid.addWidget(self.stop_button, 1, 1)
        self.speed = QSlider(Qt.Orientation.Horizontal)
        self.speed.setRange(5, 50)  # cm/s; the Create tops out at 50 cm/s
        self.speed.setValue(round(controller.speed_mps * 100))
        self.speed.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.speed.valueChanged.connect(self._speed_changed)
        self.speed_label = QLabel()
        self.hint = QLabel("Hold arrows / WASD to drive, Space stops, Esc = emergency stop")
        self.hint.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.addLayout(grid)
        layout.addWidget(self.speed_label)
        layout.addWidget(self.speed)
        layout.addWidget(self.hint)
        layout.addStretch(1)
        controller.estop_changed.connect(self._estop_changed)
        self._speed_changed(self.speed.value())

    def _speed_changed(self, cm_per_s: int) -> None:
        self.controller.set_speed(cm_per_s / 100.0)
        self.speed_label.setText(f"Speed {cm_per_s / 100.0:.2f} m/s")

    def _estop_changed(self, engaged: bool) -> None:
        for button in self.buttons.values():
            button.setEnabled(not engaged)
