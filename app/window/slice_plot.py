"""The current slice seen from above in the robot frame: spikes, fitted lines and the band pseudo-scan.

When the result carries a merged Kinect + laser scan (`scan_source` per beam),
the scan is drawn coloured by the sensor each beam came from instead.
A laser log (`set_scan_view`) has no depth slice: its laser scan is the slice.

Forward (x) points up and left (y) points left, as the operator sees the depth
image, so the slice and the image match left for left.
"""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from numpy.typing import NDArray
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QVBoxLayout, QWidget

from app.window import geometry
from app.window.plot_style import add_legend, cache_axes
from core.depth import SlicePoints, column_lateral
from core.lines import Lines
from core.records import Intrinsics, Pose2D, Scan
from core.scan_merge import SOURCE_KINECT, SOURCE_LASER
from core.spikes import Spikes

LINE_RGB = (0, 215, 200)  # the map's line-landmark colour
KINECT_RGB = (120, 200, 255)
LASER_RGB = (255, 150, 60)
JUMP_M = 0.15  # neighbouring pixels farther apart than this are different surfaces


def surface_links(x_m: np.ndarray, y_m: np.ndarray, jump_m: float = JUMP_M) -> np.ndarray:
    """Which neighbouring slice points to join: same surface only, so depth jumps draw no spokes."""
    step = np.hypot(np.diff(x_m), np.diff(y_m))
    links = np.zeros(len(x_m), dtype=bool)
    links[:-1] = step < jump_m  # NaN compares false: blanked pixels break the line too
    return links


class SlicePlot(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.plot = pg.PlotWidget()
        self.plot.setMenuEnabled(False)
        item = self.plot.getPlotItem()
        item.setAspectLocked(True)
        item.showGrid(x=True, y=True, alpha=0.25)
        item.getViewBox().invertX(True)  # robot y (left) increases to the left of the screen
        item.setLabel("bottom", "y, left (m)")
        item.setLabel("left", "x, forward (m)")
        self._legend = add_legend(item, (5, 5))
        cache_axes(item)
        dash = pg.QtCore.Qt.PenStyle.DashLine
        self.fov = pg.PlotCurveItem(pen=pg.mkPen((150, 150, 150), width=1, style=dash), name="field of view")
        self.robot = pg.PlotCurveItem(pen=pg.mkPen((230, 230, 230), width=2), connect="finite")
        self.points = pg.PlotCurveItem(pen=pg.mkPen((90, 170, 255), width=1.5), connect="finite", name="slice")
        self.rejected = pg.ScatterPlotItem(size=8, pen=pg.mkPen((255, 120, 120, 120)), brush=None,
                                           name="rejected candidates")
        self.spikes = pg.ScatterPlotItem(size=11, pen=pg.mkPen("w"), brush=pg.mkBrush(255, 30, 30), name="spikes")
        self.isolated = pg.ScatterPlotItem(size=4, pen=None, brush=pg.mkBrush(90, 170, 255))
        # The band pseudo-scan, faint and under the slice: a curve joining neighbouring beams on one surface.
        # A scatter of its 640 points cost several times more per frame (ScatterPlotItem.setData is Python).
        self.band = pg.PlotCurveItem(pen=pg.mkPen((210, 210, 210, 110), width=1), connect="finite",
                                     name="band scan")
        self.lines = pg.PlotCurveItem(pen=pg.mkPen(LINE_RGB, width=3), connect="finite", name="fitted lines")
        # The merged scan, one curve per source; the legend gets them when a merged scan first arrives.
        self.merged_kinect = pg.PlotCurveItem(pen=pg.mkPen(KINECT_RGB, width=2), connect="finite")
        self.merged_laser = pg.PlotCurveItem(pen=pg.mkPen(LASER_RGB, width=2), connect="finite")
        for layer in (self.fov, self.robot, self.band, self.merged_kinect, self.merged_laser, self.points,
                      self.isolated, self.lines, self.rejected, self.spikes):
            item.addItem(layer)
        rx, ry = geometry.robot_marker(Pose2D(0.0, 0.0, 0.0), 0.3)
        self.robot.setData(ry, rx)  # plotted as (y, x): forward is up
        item.setXRange(-2.5, 2.5)
        item.setYRange(-0.3, 4.5)
        self.show_band = QCheckBox("Band scan (grey)")
        self.show_band.setChecked(True)
        self.show_band.toggled.connect(self.band.setVisible)
        self.show_lines = QCheckBox("Fitted lines")
        self.show_lines.setChecked(True)
        self.show_lines.toggled.connect(self.lines.setVisible)
        toggles = QHBoxLayout()
        for box in (self.show_lines, self.show_band):
            toggles.addWidget(box)
        toggles.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(toggles)
        layout.addWidget(self.plot, 1)
        self._fov_for: Intrinsics | None = None
        self._scan_view = False  # the view is framed for a laser log's scan (set_scan_view)
        self._band_for: Scan | None = None
        self._merged_for: Scan | None = None
        self._merged_shown = False

    def set_field_of_view(self, intrinsics: Intrinsics, range_m: float = 4.5) -> None:
        if intrinsics == self._fov_for and not self._scan_view:
            return
        if self._scan_view:  # back from a log: the Kinect's framing
            self._scan_view = False
            self._rename(self.points, "slice")
            self.plot.getPlotItem().setRange(xRange=(-2.5, 2.5), yRange=(-0.3, 4.5))
        lateral = column_lateral(intrinsics)
        angles = [math.atan(lateral[0]), math.atan(lateral[-1])]
        arc = np.linspace(angles[0], angles[1], 30)
        x = np.concatenate([[0.0], range_m * np.cos(arc), [0.0]])
        y = np.concatenate([[0.0], range_m * np.sin(arc), [0.0]])
        self.fov.setData(y, x)
        self._fov_for = intrinsics

    def set_scan_view(self, angle_min_rad: float, angle_max_rad: float, range_m: float) -> None:
        """A laser's field of view (laser frame) instead of the camera's, framed to `range_m` all round."""
        arc = np.linspace(angle_min_rad, angle_max_rad, 60)
        x = np.concatenate([[0.0], range_m * np.cos(arc), [0.0]])
        y = np.concatenate([[0.0], range_m * np.sin(arc), [0.0]])
        self.fov.setData(y, x)
        self._fov_for = None
        self._scan_view = True
        self._rename(self.points, "laser scan")
        back = -range_m if angle_max_rad - angle_min_rad > math.pi else -0.1 * range_m
        self.plot.getPlotItem().setRange(xRange=(-range_m, range_m), yRange=(back, range_m))

    def _rename(self, item: pg.GraphicsObject, text: str) -> None:
        label = self._legend.getLabel(item)
        if label is not None:
            label.setText(text)

    def draw(self, sliced: SlicePoints, found: Spikes, lines: Lines | None = None, scan: Scan | None = None,
             scan_source: NDArray[np.uint8] | None = None) -> None:
        x, y = np.asarray(sliced.x_m), np.asarray(sliced.y_m)
        links = surface_links(x, y)
        self.points.setData(y, x, connect=links)
        # Points joined to neither neighbour (a chair leg one pixel wide) would vanish from the line.
        alone = np.isfinite(x) & ~links & ~np.concatenate([[False], links[:-1]])
        self.isolated.setData(x=y[alone], y=x[alone])
        self.spikes.setData(x=np.asarray(found.y_m), y=np.asarray(found.x_m))
        self.rejected.setData(x=np.asarray(found.rejected_y_m), y=np.asarray(found.rejected_x_m))
        lx, ly = geometry.robot_segments(lines.features if lines is not None else ())
        self.lines.setData(ly, lx, connect="finite")
        if scan is None:  # a frame that integrated no scan (the laser's are 10 Hz, the EKF grid's 6 Hz): keep the last
            return
        if scan_source is not None and len(scan_source) == len(scan.ranges_m):
            self._draw_merged(scan, np.asarray(scan_source))
            return
        self._hide_merged()
        self._draw_band(scan)

    def _draw_band(self, scan: Scan | None) -> None:
        if scan is self._band_for or not self.band.isVisible():
            return
        self._band_for = scan
        if scan is None:
            self.band.setData(x=[], y=[])
            return
        ranges, angles = np.asarray(scan.ranges_m), np.asarray(scan.angles_rad)
        finite = np.where(np.isfinite(ranges), ranges, np.nan)  # no-return (+inf) beams are gaps, like NaN ones
        x, y = finite * np.cos(angles), finite * np.sin(angles)
        self.band.setData(y, x, connect=surface_links(x, y))

    def _draw_merged(self, scan: Scan, source: NDArray[np.uint8]) -> None:
        """The merged scan by source: Kinect beams blue, laser beams orange, joined only within a source."""
        if scan is self._merged_for:
            return
        self._merged_for = scan
        if not self._merged_shown:  # the laser looks all round: show the whole scan, with a legend
            self._merged_shown = True
            self.band.setData(x=[], y=[])
            self._band_for = None
            self._legend.addItem(self.merged_kinect, "merged: Kinect")
            self._legend.addItem(self.merged_laser, "merged: laser")
            self.plot.getPlotItem().setRange(xRange=(-6.0, 6.0), yRange=(-6.0, 6.0))
        ranges, angles = np.asarray(scan.ranges_m), np.asarray(scan.angles_rad)
        finite = np.where(np.isfinite(ranges), ranges, np.nan)
        x, y = finite * np.cos(angles), finite * np.sin(angles)
        links = surface_links(x, y)
        for curve, kind in ((self.merged_kinect, SOURCE_KINECT), (self.merged_laser, SOURCE_LASER)):
            mine = source == kind
            curve.setData(np.where(mine, y, np.nan), np.where(mine, x, np.nan),
                          connect=links & mine & np.concatenate([mine[1:], [False]]))

    def _hide_merged(self) -> None:
        if not self._merged_shown:
            return
        self._merged_shown = False
        self._merged_for = None
        for curve in (self.merged_kinect, self.merged_laser):
            curve.setData(x=[], y=[])
            self._legend.removeItem(curve)
