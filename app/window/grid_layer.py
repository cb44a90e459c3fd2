"""The occupancy grid under the map: one ImageItem, refreshed a few times a second.

The log-odds grid is shown as an 8-bit indexed image through a 256-entry
palette (map_server's look: free white-ish, unknown a neutral grey, occupied
near black), which Qt draws without any per-pixel conversion in Python.
Row 0 of the grid is the lowest y and the map's y axis points up, so the
image needs only a scale and a translation from cells to metres.

The grid is 400 x 400 cells and changes a little per frame, so it is pushed
at most every `REFRESH_S` (and only when a new grid arrived): a full
setImage per 30 Hz redraw costs more than every other map layer together
(measured with app/benchmarks/gui.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from numpy.typing import NDArray
from PySide6.QtCore import QRectF
from PySide6.QtWidgets import QGraphicsItem

from core.grid import GridMap

REFRESH_S = 0.25  # about 4 Hz: the map gains a few cells per frame, nobody sees the difference
LOGODDS_SPAN = 4.0  # |log-odds| at which a cell is drawn fully free or fully occupied
UNKNOWN_BAND = 0.05  # |log-odds| below this is "never seen" and drawn in the unknown grey
UNKNOWN_RGBA = (128, 128, 128, 90)  # neutral and a little transparent, so unexplored space stays quiet
FREE_RGB = (235, 235, 228)
OCCUPIED_RGB = (20, 20, 28)


def grid_palette() -> NDArray[np.uint8]:
    """256 RGBA entries: index 0 free ... 127 unknown ... 255 occupied; 127 is the unknown colour."""
    t = np.linspace(0.0, 1.0, 256)[:, None]
    rgb = (1.0 - t) * np.array(FREE_RGB) + t * np.array(OCCUPIED_RGB)
    lut = np.empty((256, 4), dtype=np.uint8)
    lut[:, :3] = np.round(rgb).astype(np.uint8)
    lut[:, 3] = 235
    lut[127] = UNKNOWN_RGBA
    return lut


def grid_index(logodds: NDArray[np.float32], span: float = LOGODDS_SPAN) -> NDArray[np.uint8]:
    """Palette indices for a log-odds grid: linear in log-odds, cells never updated map to 127 exactly."""
    scaled = logodds * np.float32(127.0 / span) + np.float32(127.5)
    index = np.clip(scaled, 0.0, 255.0).astype(np.uint8)
    index[np.abs(logodds) < UNKNOWN_BAND] = 127
    return index  # type: ignore[no-any-return]


class GridLayer:
    """Owns the ImageItem; `draw(grid)` is cheap to call every redraw (it refreshes rarely)."""

    def __init__(self, plot: pg.PlotItem, z: float = -20.0, opacity: float = 0.7,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.image = pg.ImageItem(axisOrder="row-major")
        self.image.setLookupTable(grid_palette())
        self.image.setLevels((0, 255))
        self.image.setZValue(z)
        self.image.setOpacity(opacity)
        # Rendered once into a device pixmap and blitted on the other redraws: a 400 x 400 indexed image
        # scaled to the view on every paint was the costliest map layer. Refreshes and zooms re-render it.
        self.image.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        plot.addItem(self.image)
        self._clock = clock
        self._drawn: GridMap | None = None
        self._drawn_at = -np.inf
        self._geometry: tuple[object, ...] = ()
        self.refreshes = 0

    def clear(self) -> None:
        self.image.clear()
        self._drawn = None
        self._drawn_at = -np.inf
        self._geometry = ()

    def set_visible(self, visible: bool) -> None:
        self.image.setVisible(visible)
        if visible:
            self._drawn_at = -np.inf  # catch up at the next redraw

    def set_opacity(self, opacity: float) -> None:
        self.image.setOpacity(float(np.clip(opacity, 0.0, 1.0)))

    def draw(self, grid: GridMap | None, force: bool = False) -> bool:
        """Show `grid` if it is new and the last refresh is old enough; True when the image changed."""
        if grid is None or grid is self._drawn or not self.image.isVisible():
            return False
        now = self._clock()
        if not force and now - self._drawn_at < REFRESH_S:
            return False
        self.image.setImage(grid_index(grid.logodds), autoLevels=False, levels=(0, 255))
        geometry = (grid.shape, grid.resolution_m, grid.origin_x_m, grid.origin_y_m)
        if geometry != self._geometry:  # new session or new grid parameters
            rows, cols = grid.shape
            res = grid.resolution_m
            self.image.setRect(QRectF(grid.origin_x_m, grid.origin_y_m, cols * res, rows * res))
            self._geometry = geometry
        self._drawn, self._drawn_at = grid, now
        self.refreshes += 1
        return True
