"""File > Open log's dialog: the log (a file or a dataset folder) and `slamdesk log`'s options for it.

The path comes from a File… or Folder… picker or is typed; what it is
(`log_options.probe`) decides which options apply: a laser log file gets
lenient reading and the Kinect-like crop (`--fov-deg`, `--range-m A:B`), a
MRCLAM folder its robot and the association (ids or ours), Victoria Park the
association ours only (its trees carry no ids). OK checks the options
(`log_options.check`) and says what is wrong under the fields instead of
closing. The last folder and options are remembered (QSettings).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSettings, Signal
from PySide6.QtGui import QStandardItemModel
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from app.window.log_options import MRCLAM, VICTORIA, LogKind, LogOptions, check, parse_options, probe
from app.window.log_source import LOG_FILTER

ASSOCIATION_LABELS = (("ids", "ids: the dataset's landmark identities"),
                      ("ours", "ours: SlamDesk's own association"))
KIND_TEXT = {MRCLAM: "UTIAS MRCLAM folder: odometry and barcode sightings", VICTORIA:
             "Victoria Park folder: dead reckoning and tree sightings (no ids)", "laser": "laser log file"}


class LogOptionsDialog(QDialog):
    """Emits `chosen(path, options)` on OK; the fields that do not apply to the log are disabled."""

    chosen = Signal(object, object)  # Path, LogOptions

    def __init__(self, settings: QSettings, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Open log for replay")
        self._settings = settings
        self._kind: LogKind | None = None
        self.path = QLineEdit(str(settings.value("log/path", "")))
        self.path.setPlaceholderText("a log file, or a MRCLAM / Victoria Park folder")
        self.path.textChanged.connect(self._path_changed)
        self.pick_file, self.pick_folder = QPushButton("File…"), QPushButton("Folder…")
        self.pick_file.clicked.connect(self._ask_file)
        self.pick_folder.clicked.connect(self._ask_folder)
        self.kind = QLabel("")
        self.robot = QComboBox()
        self.association = QComboBox()
        for value, label in ASSOCIATION_LABELS:
            self.association.addItem(label, value)
        self.lenient = QCheckBox("Skip and count malformed lines (lenient)")
        self.fov = QLineEdit()
        self.fov.setPlaceholderText("full scan (e.g. 57 for a Kinect)")
        self.range = QLineEdit()
        self.range.setPlaceholderText("every reading (e.g. 0.6:6)")
        self.error = QLabel("")
        self.error.setWordWrap(True)
        self.error.setStyleSheet("color: #d02020;")
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self._ok)
        self.buttons.rejected.connect(self.reject)
        self._layout()
        self._restore()
        self._path_changed(self.path.text())

    def _layout(self) -> None:
        row = QHBoxLayout()
        for widget in (self.path, self.pick_file, self.pick_folder):
            row.addWidget(widget)
        form = QFormLayout()
        form.addRow("Log", row)
        form.addRow("", self.kind)
        form.addRow("Robot", self.robot)
        form.addRow("Association", self.association)
        form.addRow("", self.lenient)
        form.addRow("Field of view (deg)", self.fov)
        form.addRow("Range window (m)", self.range)
        column = QVBoxLayout(self)
        column.addLayout(form)
        column.addWidget(self.error)
        column.addWidget(self.buttons)
        self.setMinimumWidth(560)

    def _restore(self) -> None:
        s = self._settings
        self.lenient.setChecked(str(s.value("log/lenient", "false")).lower() in ("true", "1"))
        self.fov.setText(str(s.value("log/fov_deg", "")))
        self.range.setText(str(s.value("log/range_m", "")))
        index = self.association.findData(str(s.value("log/association", "ids")))
        self.association.setCurrentIndex(max(0, index))

    def _start_dir(self) -> str:
        return str(self._settings.value("files/logs_dir", str(Path.home())))

    def _ask_file(self) -> None:
        name, _ = QFileDialog.getOpenFileName(self, "Open log for replay", self._start_dir(), LOG_FILTER)
        if name:
            self.path.setText(name)

    def _ask_folder(self) -> None:
        name = QFileDialog.getExistingDirectory(self, "Open a MRCLAM or Victoria Park folder", self._start_dir())
        if name:
            self.path.setText(name)

    def _path_changed(self, text: str) -> None:
        """What the path is decides the fields that apply (a listing, never a read: this is the GUI thread)."""
        self.error.setText("")
        try:
            self._kind = probe(Path(text)) if text.strip() else None
        except (OSError, ValueError) as error:
            self._kind = None
            self.kind.setText(str(error).split(": ", 1)[-1])
        kind = self._kind
        if kind is not None:
            surveyed = ", with surveyed landmarks" if kind.surveyed else ""
            self.kind.setText(KIND_TEXT.get(kind.kind, kind.kind) + surveyed)
        self._fill_robots(kind)
        landmarks = kind is not None and kind.landmarks
        self.association.setEnabled(landmarks)
        self._enable_ids(kind is None or kind.has_ids)
        for field in (self.fov, self.range):
            field.setEnabled(not landmarks)
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(kind is not None)

    def _fill_robots(self, kind: LogKind | None) -> None:
        last = self.robot.currentData()
        self.robot.clear()
        robots = kind.robots if kind is not None and kind.kind == MRCLAM else ()
        for robot in robots:
            self.robot.addItem(f"Robot {robot}", robot)
        if kind is not None and kind.kind == MRCLAM and not robots:
            self.robot.addItem("the folder's one robot", None)
        remembered = last if last is not None else self._settings.value("log/robot")
        index = self.robot.findData(int(remembered)) if str(remembered).isdigit() else -1  # type: ignore[arg-type]
        self.robot.setCurrentIndex(max(0, index))
        self.robot.setEnabled(len(robots) > 1)

    def _enable_ids(self, enabled: bool) -> None:
        """ids only for logs that carry them (not Victoria Park): the item is greyed out, ours chosen."""
        model = self.association.model()
        item = model.item(0) if isinstance(model, QStandardItemModel) else None
        if item is not None:
            item.setEnabled(enabled)
            item.setToolTip("" if enabled else "this log's sightings carry no landmark ids")
        if not enabled and self.association.currentData() == "ids":
            self.association.setCurrentIndex(self.association.findData("ours"))

    def options(self) -> LogOptions:
        """The options as the fields say (a ValueError naming the field when one is wrong)."""
        landmarks = self._kind is not None and self._kind.landmarks
        robot = self.robot.currentData() if landmarks else None
        association = str(self.association.currentData()) if landmarks else None
        fov, window = ("", "") if landmarks else (self.fov.text(), self.range.text())
        return parse_options(robot, association, self.lenient.isChecked(), fov, window)

    def _ok(self) -> None:
        path = Path(self.path.text().strip())
        try:
            kind = self._kind if self._kind is not None else probe(path)
            options = self.options()
            check(path, kind, options)
        except (OSError, ValueError) as error:
            self.error.setText(str(error))
            return
        self._remember(path, options)
        self.accept()
        self.chosen.emit(path, options)

    def _remember(self, path: Path, options: LogOptions) -> None:
        s = self._settings
        s.setValue("log/path", str(path))
        s.setValue("files/logs_dir", str(path.parent))
        s.setValue("log/lenient", options.lenient)
        if options.robot is not None:
            s.setValue("log/robot", options.robot)
        if options.association is not None:
            s.setValue("log/association", options.association)
        if self._kind is not None and not self._kind.landmarks:
            s.setValue("log/fov_deg", self.fov.text().strip())
            s.setValue("log/range_m", self.range.text().strip())
