"""The live depth image: colour-mapped depth, blanked pixels in their own colours, the slice row.

Humans are magenta and bad or reflective data (no reading) a flat grey, both
far from any colour of the depth map, as in seed 000 Fig. 5. The image is
shown as an 8-bit indexed image through a 256-entry palette, pushed with
setImage(autoLevels=False); the mask toggles only change the palette.

A source without depth (a laser log) gets a plain placeholder instead of the
image (`show_no_depth`); a result with an empty depth image shows it too.
"""

from __future__ import annotations

import functools

import numpy as np
import pyqtgraph as pg
from numpy.typing import NDArray
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from core.depth import Blanked

DEPTH_RANGE_M = (0.5, 4.5)
HUMAN_RGBA = (255, 0, 255, 255)
BAD_RGBA = (120, 120, 120, 255)
HIDDEN_RGBA = (0, 0, 0, 255)
HUMAN_INDEX, BAD_INDEX = 254, 255  # reserved palette entries; 0-253 are depth
STRIDE = 2  # draw every second pixel: the dock is smaller than 640 px and it quarters the cost


def depth_colormap() -> pg.ColorMap:
    """Turbo reversed: near is red, far is blue; it contains neither the magenta nor the grey of the masks.

    Built as a new map: `pg.colormap.get` returns a shared cached object, which must not be reversed.
    """
    colors = pg.colormap.get("turbo").getLookupTable(nPts=HUMAN_INDEX, alpha=True)[::-1]
    return pg.ColorMap(np.linspace(0.0, 1.0, HUMAN_INDEX), colors)


def palette(show_human: bool, show_bad: bool) -> NDArray[np.uint8]:
    """256 RGBA entries: the depth colours, then the human and bad-data colours (or black when hidden)."""
    lut = np.empty((256, 4), dtype=np.uint8)
    lut[:HUMAN_INDEX] = depth_colormap().getLookupTable(nPts=HUMAN_INDEX, alpha=True)
    lut[HUMAN_INDEX] = HUMAN_RGBA if show_human else HIDDEN_RGBA
    lut[BAD_INDEX] = BAD_RGBA if show_bad else HIDDEN_RGBA
    return lut


@functools.cache
def millimetre_lut(depth_range_m: tuple[float, float] = DEPTH_RANGE_M) -> NDArray[np.uint8]:
    """Palette index for every possible raw depth in mm (64 KiB, built once)."""
    lo, hi = depth_range_m
    mm = np.arange(65536, dtype=np.float64) * 0.001
    scaled = (mm - lo) * ((HUMAN_INDEX - 1) / (hi - lo))
    lut = np.clip(scaled, 0, HUMAN_INDEX - 1).astype(np.uint8)
    lut.flags.writeable = False
    return lut  # type: ignore[no-any-return]


def indexed(blanked: Blanked, stride: int = STRIDE,
            depth_range_m: tuple[float, float] = DEPTH_RANGE_M) -> NDArray[np.uint8]:
    """Palette indices of a blanked depth image; drawn as an 8-bit indexed image (fast in Qt).

    Straight from the raw millimetres through a lookup table, at the drawn resolution only:
    `Blanked.depth_m` converts the whole image to float metres, which cost more than the rest
    of the depth view together. Blanked pixels get their mask colours, as before.
    """
    raw = blanked.depth_mm[::stride, ::stride]
    if raw.dtype != np.uint16:  # the records say uint16 mm; anything else is made so rather than crash
        raw = np.clip(np.nan_to_num(raw), 0, 65535).astype(np.uint16)
    index = millimetre_lut(depth_range_m)[raw]
    index[blanked.human[::stride, ::stride]] = HUMAN_INDEX
    index[blanked.bad[::stride, ::stride]] = BAD_INDEX
    return index  # type: ignore[no-any-return]


class DepthView(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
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
        self.show_human.toggled.connect(self._update_palette)
        self.show_bad.toggled.connect(self._update_palette)
        self._update_palette()
        self.show_slice.toggled.connect(self.slice_line.setVisible)
        self.counts = QLabel("")
        self.placeholder = QLabel("No depth image")
        self.placeholder.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.placeholder.setWordWrap(True)
        self.placeholder.setStyleSheet("color: #b0b0b0; background: #202020; font-size: 13pt; padding: 12px;")
        self.placeholder.hide()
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
        layout.addWidget(self.placeholder, 1)
        layout.addWidget(self.counts)
        self._toggles = (self.show_human, self.show_bad, self.show_slice)

    def show_no_depth(self, text: str) -> None:
        """The source has no depth image: say so where the image would be."""
        self.placeholder.setText(text)
        if self.placeholder.isHidden():
            self.plot.hide()
            for box in self._toggles:
                box.hide()
            self.counts.setText("")
            self.placeholder.show()

    def show_depth(self) -> None:
        """Back to the image (a source with depth)."""
        if not self.placeholder.isHidden():
            self.placeholder.hide()
            self.plot.show()
            for box in self._toggles:
                box.show()

    def _update_palette(self) -> None:
        self.image.setLookupTable(palette(self.show_human.isChecked(), self.show_bad.isChecked()))
        self.image.setLevels((0, 255))

    def draw(self, blanked: Blanked, slice_row: int) -> None:
        if not blanked.depth_mm.size:  # a scan-only source (core.log_step.NO_DEPTH)
            if self.placeholder.isHidden():
                self.show_no_depth("No depth image in this frame")
            return
        self.show_depth()
        index = indexed(blanked)
        self.image.setImage(index, autoLevels=False, levels=(0, 255))
        if blanked.depth_mm.shape != self._shape:  # first frame or a new camera: frame it once
            self._shape = blanked.depth_mm.shape
            height, width = self._shape
            self.image.setRect(0, 0, width, height)  # image coordinates stay full-resolution pixels
            view = self.plot.getPlotItem().getViewBox()
            view.autoRange(padding=0.0)
            view.disableAutoRange()  # no bounds recomputation on every new image
        self.slice_line.setValue(slice_row)
        total = blanked.human.size
        self.counts.setText(f"humans {100.0 * np.count_nonzero(blanked.human) / total:.1f} %   "
                            f"bad data {100.0 * np.count_nonzero(blanked.bad) / total:.1f} %   slice row {slice_row}")
