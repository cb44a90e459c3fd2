"""The parameter panel: every section and field built from `field_specs`, applied live.

The panel owns the current `SlamParams`; an edit makes a new object with
`with_value` (which validates) and emits it, so the worker uses it from its
next frame. An invalid combination is refused with the reason shown and the
editor put back.
"""

from __future__ import annotations

import logging
from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)

from app.window.file_io import run_in_pool
from app.window.param_editors import FieldEditor
from core.params import SECTIONS, SlamParams, field_specs, load_params, params_to_toml

log = logging.getLogger(__name__)
TITLES = {"depth": "Depth, slice and band", "spikes": "Spike landmarks", "association": "Association",
          "ekf": "EKF noise", "lines": "Line landmarks (RANSAC)", "frontend": "Front end",
          "grid": "Occupancy grid", "people": "People", "laser": "Laser and Kinect mounts (merged scan)",
          "hector": "Hector scan matching", "rbpf": "Particle filter (RBPF, GMapping names)",
          "graph": "Pose graph"}


class ParamPanel(QWidget):
    params_changed = Signal(object)  # SlamParams
    load_requested = Signal()
    save_requested = Signal()
    file_done = Signal(str)  # a message after a save or load finished
    file_failed = Signal(str)

    def __init__(self, params: SlamParams | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._params = params or SlamParams()
        self.editors: dict[str, FieldEditor] = {}
        self.message = QLabel("")
        self.message.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self._scroll_area(), 1)
        layout.addWidget(self.message)
        layout.addLayout(self._buttons())
        self._show(self._params)

    @property
    def params(self) -> SlamParams:
        return self._params

    def _scroll_area(self) -> QScrollArea:
        body = QWidget()
        column = QVBoxLayout(body)
        for section in SECTIONS:
            box = QGroupBox(TITLES.get(section.SECTION, section.SECTION))
            form = QFormLayout(box)
            form.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapLongRows)  # long labels go above
            for spec in field_specs(section):
                editor = FieldEditor(f"{section.SECTION}.{spec.name}", spec)
                editor.edited.connect(self._edited)
                unit = f" ({editor.unit})" if editor.unit else ""
                label = QLabel(f"{editor.label}{unit}")
                label.setToolTip(editor.dotted)
                form.addRow(label, editor)
                self.editors[editor.dotted] = editor
            column.addWidget(box)
        column.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        scroll.setWidget(body)
        return scroll

    def _buttons(self) -> QHBoxLayout:
        row = QHBoxLayout()
        for text, handler in (("Load…", self.load_requested.emit), ("Save…", self.save_requested.emit),
                              ("Defaults", self.reset)):
            button = QPushButton(text)
            button.clicked.connect(handler)
            row.addWidget(button)
        return row

    def _show(self, params: SlamParams) -> None:
        tree = params.to_dict()
        for dotted, editor in self.editors.items():
            section, name = dotted.split(".")
            editor.set_value(tree[section][name])

    def _edited(self, dotted: str, value: object) -> None:
        try:
            new = self._params.with_value(dotted, value)
        except ValueError as error:
            self.message.setText(f"Not applied: {error}")
            log.warning("parameter not applied: %s", error)
            self._show(self._params)
            return
        self.message.setText("")
        self.apply(new)

    def apply(self, params: SlamParams) -> None:
        """Make `params` current, show them and send them on."""
        self._params = params
        self._show(params)
        self.params_changed.emit(params)

    def reset(self) -> None:
        self.apply(SlamParams())
        self.message.setText("Defaults restored.")

    def set_value(self, dotted: str, value: object) -> None:
        """Programmatic edit through the same path as the widgets (used by tests and shortcuts)."""
        self._edited(dotted, value)

    # --- files, off the GUI thread ---------------------------------------------------
    def save_to(self, path: Path) -> None:
        text = params_to_toml(self._params)
        run_in_pool(lambda: _write(path, text), lambda _: self._finished(f"Saved {path.name}."),
                    self._failed)

    def load_from(self, path: Path) -> None:
        run_in_pool(lambda: load_params(path), lambda params: self._loaded(params, path), self._failed)

    def _loaded(self, params: SlamParams, path: Path) -> None:
        self.apply(params)
        self._finished(f"Loaded {path.name}.")

    def _finished(self, text: str) -> None:
        self.message.setText(text)
        self.file_done.emit(text)

    def _failed(self, text: str) -> None:
        self.message.setText(f"File error: {text}")
        self.file_failed.emit(text)


def _write(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")
