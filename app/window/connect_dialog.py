"""Choosing a source: the simulated lab now, real hardware once its drivers land."""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QLabel,
    QRadioButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from drivers.sim.world import available_worlds

HARDWARE_UNAVAILABLE = ("Real hardware (iRobot Create over serial + Kinect) is not available in this build "
                        "yet. Use the simulated lab, or see the README for the hardware status.")


@dataclass(frozen=True, slots=True)
class ConnectChoice:
    kind: str  # "sim" or "hardware"
    world: str = "lab"
    seed: int = 1


class ConnectDialog(QDialog):
    def __init__(self, last: ConnectChoice, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Connect")
        self.sim = QRadioButton("Simulated lab")
        self.hardware = QRadioButton("iRobot Create + Kinect (hardware)")
        self.world = QComboBox()
        self.world.addItems(available_worlds())
        self.world.setCurrentText(last.world)
        self.seed = QSpinBox()
        self.seed.setRange(0, 1_000_000)
        self.seed.setValue(last.seed)
        (self.hardware if last.kind == "hardware" else self.sim).setChecked(True)
        form = QFormLayout()
        form.addRow("World", self.world)
        form.addRow("Noise seed", self.seed)
        ok_cancel = QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        buttons = QDialogButtonBox(ok_cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(self.sim)
        layout.addLayout(form)
        layout.addWidget(self.hardware)
        note = QLabel("Hardware support arrives with the Create and Kinect drivers.")
        note.setWordWrap(True)
        layout.addWidget(note)
        layout.addWidget(buttons)

    def choice(self) -> ConnectChoice:
        kind = "hardware" if self.hardware.isChecked() else "sim"
        return ConnectChoice(kind, self.world.currentText() or "lab", self.seed.value())
