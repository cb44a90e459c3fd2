"""Shared plot set-up: legends that stay readable over the data, axes that are not repainted needlessly."""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtWidgets import QGraphicsItem

LEGEND_BRUSH = (20, 20, 24, 170)  # dark and translucent: the map under the legend stays visible


def add_legend(item: pg.PlotItem, offset: tuple[int, int], columns: int = 1) -> pg.LegendItem:
    legend = item.addLegend(offset=offset, labelTextSize="8pt", brush=pg.mkBrush(*LEGEND_BRUSH),
                            colCount=columns)
    legend.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)  # it never changes once built
    return legend  # type: ignore[no-any-return]


def cache_axes(item: pg.PlotItem) -> None:
    """Axes (and the grid lines they draw) change only when the view range does.

    Every data update repaints the whole scene, so without a cache all axes
    replayed their tick pictures 30 times a second (about 1 ms per redraw,
    measured with app/benchmarks/gui.py). With a device-coordinate cache Qt
    blits a pixmap until the axis itself calls update() on a range change.
    """
    for name in ("left", "bottom", "right", "top"):
        axis = item.getAxis(name)
        axis.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
