"""The live depth image: colour-mapped depth, blanked pixels in their own colours, the slice row.

Humans are magenta and bad or reflective data (no reading) a flat grey, both
far from any colour of the depth map, as in seed 000 Fig. 5. One RGBA image is
composed per redraw and pushed with setImage(autoLevels=False).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from numpy.typing import NDArray
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from core.depth import Blanked

DEPTH_RANGE_M = (0.5, 4.5)
HUMAN_RGBA = (255, 0, 255, 255)
BAD_RGBA = (120, 120, 120, 255)
HIDDEN_RGBA = (0, 0, 0, 255)


def depth_colormap() -> pg.ColorMap:
    """Turbo reversed: near is red, far is blue; it contains neither the magenta nor the grey of the masks."""
    cmap = pg.colormap.get("turbo")
    cmap.reverse()
    return cmap


def depth_lut() -> NDArray[np.uint8]:
    lut = depth_colormap().getLookupTable(nPts=256, alpha=True)
    return np.asarray(lut, dtype=np.uint8)


def compose(blanked: Blanked, lut: NDArray[np.uint8], show_human: bool, show_bad: bool,
            depth_range_m: tuple[float, float] = DEPTH_RANGE_M) -> NDArray[np.uint8]:
    """An (h, w, 4) RGBA picture of a blanked depth image."""
    lo, hi = depth_range_m
    scaled = (np.nan_to_num(blanked.depth_m, nan=lo) - lo) * (255.0 / (hi - lo))
    rgba = lut[np.clip(scaled, 0, 255).astype(np.uint8)]
    rgba[blanked.human] = HUMAN_RGBA if show_human else HIDDEN_RGBA
    rgba[blanked.bad] = BAD_RGBA if show_bad else HIDDEN_RGBA
    return rgba  # type: ignore[no-any-return]


class DepthView(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._lut = depth_lut()
        self.plot = pg.PlotWidget()
        self.plot.setMenuEnabled(False)
        view = self.plot.getPlotItem()
        view.setAspectLocked(True)
        view.invertY(True)  # image row 0 at the top
        view.hideAxis("bottom")
        view.hideAxis("left")
        self.image = pg.ImageItem(axisOrder="row-major")
        view.addItem(self.image)
        self.slice_line = pg.InfiniteLine(angle=0, movable=False, pen=pg.mkPen((255, 60, 60), width=2))
        view.addItem(self.slice_line)
        self.colorbar = pg.ColorBarItem(values=DEPTH_RANGE_M, colorMap=depth_colormap(),
                                        interactive=False, width=12, label="depth (m)")
        self.plot.getPlotItem().layout.addItem(self.colorbar, 2, 5)
        self.show_human = QCheckBox("Humans (magenta)")
        self.show_bad = QCheckBox("Bad / reflective (grey)")
        self.show_slice = QCheckBox("Slice row (red)")
        for box in (self.show_human, self.show_bad, self.show_slice):
            box.setChecked(True)
        self.show_slice.toggled.connect(self.slice_line.setVisible)
        self.counts = QLabel("")
        self._build_layout()
        self._shape: tuple[int, ...] = ()

    def _build_layout(self) -> None:
        toggles = QHBoxLayout()
        for widget in (self.show_human, self.show_bad, self.show_slice):
            toggles.addWidget(widget)
        toggles.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(toggles)
        layout.addWidget(self.plot, 1)
        layout.addWidget(self.counts)

    def draw(self, blanked: Blanked, slice_row: int) -> None:
        rgba = compose(blanked, self._lut, self.show_human.isChecked(), self.show_bad.isChecked())
        self.image.setImage(rgba, autoLevels=False)
        if rgba.shape != self._shape:  # first frame or a new camera: frame the whole image once
            self._shape = rgba.shape
            self.plot.getPlotItem().getViewBox().autoRange(padding=0.0)
        self.slice_line.setValue(slice_row)
        total = blanked.human.size
        self.counts.setText(f"humans {100.0 * blanked.human.sum() / total:.1f} %   "
                            f"bad data {100.0 * blanked.bad.sum() / total:.1f} %   slice row {slice_row}")
