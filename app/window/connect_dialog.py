"""Choosing a source: the simulated lab, or a Create on a serial port with a Kinect backend."""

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

from drivers.create.ports import available_ports
from drivers.kinect.factory import BACKEND_LABELS, HARDWARE_BACKENDS
from drivers.sim.world import available_worlds

HARDWARE_UNAVAILABLE = "That source is not available. Use the simulated lab, or see the README for the hardware."


@dataclass(frozen=True, slots=True)
class ConnectChoice:
    kind: str  # "sim" or "hardware"
    world: str = "lab"
    seed: int = 1
    port: str = ""  # a serial port name or pyserial URL, for hardware
    model: str = "create2"
    kinect: str = "freenect"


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
        self.port = QComboBox()
        self.port.setEditable(True)  # COM3, /dev/ttyUSB0 or any pyserial URL such as socket://host:port
        for info in available_ports():
            self.port.addItem(f"{info.device}  {info.description}", info.device)
        self.port.setEditText(last.port or self.port.currentData() or "")
        self.model = QComboBox()
        self.model.addItems(["create2", "create1"])
        self.model.setCurrentText(last.model)
        self.kinect = QComboBox()
        for kind in HARDWARE_BACKENDS:
            self.kinect.addItem(BACKEND_LABELS[kind], kind)
        self.kinect.setCurrentIndex(max(0, self.kinect.findData(last.kinect)))
        hardware_form = QFormLayout()
        hardware_form.addRow("Serial port", self.port)
        hardware_form.addRow("Create model", self.model)
        hardware_form.addRow("Kinect", self.kinect)
        ok_cancel = QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        buttons = QDialogButtonBox(ok_cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(self.sim)
        layout.addLayout(form)
        layout.addWidget(self.hardware)
        layout.addLayout(hardware_form)
        note = QLabel("The Kinect backends are untested on hardware; a missing library says what to install.")
        note.setWordWrap(True)
        layout.addWidget(note)
        layout.addWidget(buttons)

    def choice(self) -> ConnectChoice:
        kind = "hardware" if self.hardware.isChecked() else "sim"
        port = self.port.currentData() if self.port.currentText().startswith(str(self.port.currentData())) else None
        return ConnectChoice(kind, self.world.currentText() or "lab", self.seed.value(),
                             str(port or self.port.currentText().strip()), self.model.currentText(),
                             str(self.kinect.currentData()))
