"""One editor per parameter field, built from its dataclass metadata (lo, hi, step, unit, label, options)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QComboBox, QDoubleSpinBox, QHBoxLayout, QSlider, QSpinBox, QWidget


def decimals_for(step: float) -> int:
    """Enough decimals to show every multiple of `step` exactly (0.005 -> 3)."""
    text = f"{step:.10f}".rstrip("0")
    return max(0, len(text.split(".")[1])) if "." in text else 0


class FieldEditor(QWidget):
    """Slider plus spin box (numbers) or a combo box (options); emits `edited(dotted, value)`."""

    edited = Signal(str, object)

    def __init__(self, dotted: str, spec: dataclasses.Field[Any], parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.dotted = dotted
        meta = spec.metadata
        self.label = str(meta.get("label", spec.name))
        self.unit = str(meta.get("unit", ""))
        self.is_int = isinstance(spec.default, int) and not isinstance(spec.default, bool)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.combo: QComboBox | None = None
        self.slider: QSlider | None = None
        self.spin: QSpinBox | QDoubleSpinBox | None = None
        if "options" in meta:
            self.combo = QComboBox()
            self.combo.addItems(list(meta["options"]))
            self.combo.currentTextChanged.connect(lambda text: self.edited.emit(self.dotted, text))
            layout.addWidget(self.combo, 1)
            return
        self.lo, self.hi, self.step = float(meta["lo"]), float(meta["hi"]), float(meta["step"])
        self._build_numeric(layout)

    def _build_numeric(self, layout: QHBoxLayout) -> None:
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, max(1, round((self.hi - self.lo) / self.step)))
        self.slider.setFocusPolicy(Qt.FocusPolicy.ClickFocus)  # arrow keys stay with teleop
        if self.is_int:
            spin: QSpinBox | QDoubleSpinBox = QSpinBox()
            spin.setRange(int(self.lo), int(self.hi))
            spin.setSingleStep(max(1, int(self.step)))
        else:
            spin = QDoubleSpinBox()
            spin.setDecimals(decimals_for(self.step))
            spin.setRange(self.lo, self.hi)
            spin.setSingleStep(self.step)
        spin.setKeyboardTracking(False)  # typing "0.5" must not apply "0" first
        spin.setMinimumWidth(80)  # the unit is in the row label, so the box only holds the number
        spin.setToolTip(f"{self.lo:g} to {self.hi:g} {self.unit}, step {self.step:g}")
        self.slider.setMinimumWidth(90)
        self.spin = spin
        self.slider.valueChanged.connect(self._slider_moved)
        spin.valueChanged.connect(self._spin_changed)
        layout.addWidget(self.slider, 1)
        layout.addWidget(spin)

    def value_at(self, position: int) -> float | int:
        value = self.lo + position * self.step
        if self.is_int:
            return int(round(value))
        return round(min(self.hi, value), decimals_for(self.step))

    def set_value(self, value: object) -> None:
        """Show `value` without emitting `edited` (the model changed, not the operator)."""
        if self.combo is not None:
            self.combo.blockSignals(True)
            self.combo.setCurrentText(str(value))
            self.combo.blockSignals(False)
            return
        assert self.slider is not None and self.spin is not None
        number = float(value)  # type: ignore[arg-type]
        for widget in (self.slider, self.spin):
            widget.blockSignals(True)
        self.slider.setValue(round((number - self.lo) / self.step))
        self.spin.setValue(int(number) if self.is_int else number)  # type: ignore[arg-type]
        for widget in (self.slider, self.spin):
            widget.blockSignals(False)

    def _slider_moved(self, position: int) -> None:
        value = self.value_at(position)
        assert self.spin is not None
        self.spin.blockSignals(True)
        self.spin.setValue(value)  # type: ignore[arg-type]
        self.spin.blockSignals(False)
        self.edited.emit(self.dotted, value)

    def _spin_changed(self, value: float) -> None:
        if not math.isfinite(value):
            return
        assert self.slider is not None
        self.slider.blockSignals(True)
        self.slider.setValue(round((value - self.lo) / self.step))
        self.slider.blockSignals(False)
        number = int(value) if self.is_int else round(float(value), decimals_for(self.step))
        self.edited.emit(self.dotted, number)
