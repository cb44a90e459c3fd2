"""The map in the world (start) frame: grid, landmarks, line landmarks, rings, gates, ellipses, trajectories.

Every layer is one pyqtgraph item created once and updated in place
(setData, setImage); the shapes come from `geometry` as NaN-separated
polylines. The occupancy grid lies under everything (`grid_layer`). The
legend lists what the source and backend draw (`map_legend`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QResizeEvent
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QPushButton, QSlider, QVBoxLayout, QWidget

from app.window import geometry
from app.window.backend_layers import GraphLayer, ParticleLayer
from app.window.grid_layer import GridLayer
from app.window.landmark_log import LandmarkLogUpdate
from app.window.map_legend import LegendChoice, MapLegend, entries
from app.window.match_quality import QualityLabel
from app.window.model import SessionModel
from app.window.plot_style import add_legend, cache_axes
from app.window.records import FrameUpdate
from core.records import LineLandmark

DASH = pg.QtCore.Qt.PenStyle.DashLine
DOT = pg.QtCore.Qt.PenStyle.DotLine
LINE_RGB = (0, 215, 200)  # line landmarks: teal, apart from the red spikes and the blue SLAM path
GRID_OPACITY_PERCENT = 80
SURVEYED_RGB = (60, 220, 90)  # the ground truth's green: the surveyed landmarks are the truth of a landmark log


PICK_PIXELS = 10  # a click this close to a loop closure selects it


class MapView(QWidget):
    follow_changed = Signal(bool)
    closure_clicked = Signal(int)  # the edge index of the loop closure clicked near

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.plot = pg.PlotWidget()
        item = self.plot.getPlotItem()
        item.setAspectLocked(True)
        item.showGrid(x=True, y=True, alpha=0.2)
        item.setLabel("bottom", "x (m, start frame)")
        item.setLabel("left", "y (m)")
        self.legend = add_legend(item, (8, 8), columns=2)  # 15 entries: one column covered a third of the room
        cache_axes(item)
        self._make_layers(item)
        self.particle_layer = ParticleLayer(item)
        self.graph_layer = GraphLayer(item)
        self.quality = QualityLabel(self.plot)  # floats over the map's bottom-right corner: no layout space taken
        self._quality_text = ""
        self.map_legend = MapLegend(self.legend)
        self._legend_choice = LegendChoice()
        self.plot.scene().sigMouseClicked.connect(self._clicked)
        self.follow = QCheckBox("Follow robot")
        self.show_truth = QCheckBox("Ground truth")
        self.show_truth.setChecked(True)
        self.show_truth.toggled.connect(self._apply_truth_visibility)
        self.follow.toggled.connect(self.follow_changed)
        self.reset_button = QPushButton("Fit map")
        self.reset_button.clicked.connect(self.fit)
        self.show_grid = QCheckBox("Grid")
        self.show_grid.setChecked(True)
        self.show_grid.toggled.connect(self._apply_grid_visibility)
        self.grid_opacity = QSlider(Qt.Orientation.Horizontal)
        self.grid_opacity.setRange(0, 100)
        self.grid_opacity.setValue(GRID_OPACITY_PERCENT)
        self.grid_opacity.setMaximumWidth(120)
        self.grid_opacity.setMinimumWidth(60)
        self.grid_opacity.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # arrow keys stay with teleop
        self.grid_opacity.setToolTip("Occupancy grid opacity")
        self.grid_opacity.valueChanged.connect(lambda percent: self.grid.set_opacity(percent / 100.0))
        item.getViewBox().sigRangeChangedManually.connect(lambda *_: self.follow.setChecked(False))
        self._build_layout()
        item.setXRange(-1.0, 5.0)
        item.setYRange(-1.5, 3.5)

    def _make_layers(self, item: pg.PlotItem) -> None:
        # Plain curve and scatter items (not PlotDataItem): less work per setData at 30 Hz.
        def curve(color: tuple[int, ...], width: float = 1.0, style: object = None, name: str | None = None,
                  z: float = 0.0) -> pg.PlotCurveItem:
            pen = pg.mkPen(color, width=width) if style is None else pg.mkPen(color, width=width, style=style)
            c = pg.PlotCurveItem(pen=pen, connect="finite", name=name)
            c.setZValue(z)
            item.addItem(c)
            return c

        def dots(symbol: str, size: float, brush: object, pen: object, name: str, z: float) -> pg.ScatterPlotItem:
            d = pg.ScatterPlotItem(symbol=symbol, size=size, brush=brush, pen=pen, name=name)
            d.setZValue(z)
            item.addItem(d)
            return d

        self.grid = GridLayer(item, z=-20, opacity=GRID_OPACITY_PERCENT / 100.0)
        self.walls = curve((110, 110, 110), 1.0, name="walls (truth)", z=-10)
        # A wide translucent underlay, so the SLAM line on top of it stays visible.
        self.truth = curve((60, 220, 90, 140), 5.0, name="ground truth", z=1)
        self.odom = curve((255, 170, 40), 1.5, DASH, name="dead reckoning", z=2)
        self.slam = curve((80, 170, 255), 2.0, name="SLAM", z=3)
        self.gates = curve((255, 255, 120, 170), 1.0, DASH, name="association radius", z=4)
        self.links = curve((255, 255, 120, 220), 1.0, z=5)
        self.rings = curve((255, 90, 90, 150), 1.0, name="re-detections", z=6)
        self.lm_ellipses = curve((255, 140, 220), 1.0, name="2σ ellipses", z=7)
        self.line_bands = pg.PlotCurveItem(pen=pg.mkPen((*LINE_RGB, 90), width=1.0), connect="finite",
                                           brush=pg.mkBrush(*LINE_RGB, 55), fillLevel="enclosed",
                                           name="line ±2σ")
        self.line_bands.setZValue(6.5)
        item.addItem(self.line_bands)
        self.line_segments = curve(LINE_RGB, 3.0, name="line landmarks", z=7.5)
        self.landmarks = dots("o", 6, pg.mkBrush(255, 40, 40), None, "landmarks", 8)
        # A landmark log's surveyed landmarks (aligned on the map): hollow green diamonds, under the estimates.
        self.surveyed = pg.ScatterPlotItem(symbol="d", size=13, brush=None, pen=pg.mkPen(SURVEYED_RGB, width=2))
        self.surveyed.setZValue(7.8)
        item.addItem(self.surveyed)
        self._surveyed_shown = False
        self.observations = dots("x", 8, pg.mkBrush(255, 255, 120), pg.mkPen(255, 255, 120), "observations", 9)
        self.truth_robot = curve((60, 220, 90), 1.5, z=10)
        self.robot_ellipse = curve((80, 170, 255), 1.5, DASH, z=11)
        self.robot = curve((255, 255, 255), 2.5, name="robot", z=12)
        self._drawn_lengths: dict[int, int] = {}
        self._drawn_lines: tuple[LineLandmark, ...] = ()

    def _build_layout(self) -> None:
        bar = QHBoxLayout()
        for widget in (self.follow, self.show_truth, self.show_grid, QLabel("opacity"), self.grid_opacity,
                       self.reset_button):
            bar.addWidget(widget)
        bar.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(bar)
        layout.addWidget(self.plot, 1)

    def _apply_truth_visibility(self, visible: bool) -> None:
        for layer in (self.walls, self.truth, self.truth_robot):
            layer.setVisible(visible)

    def _apply_grid_visibility(self, visible: bool) -> None:
        self.grid.set_visible(visible)
        self.grid_opacity.setEnabled(visible)

    def clear(self) -> None:
        """Forget what was drawn (a new session starts)."""
        self._drawn_lengths.clear()
        self.grid.clear()
        self._drawn_lines = ()
        for layer in (self.line_segments, self.line_bands):
            layer.setData([], [])
        self.particle_layer.clear()
        self.graph_layer.clear()
        self._draw_surveyed(None)

    def set_outline(self, outline_xy: np.ndarray | None) -> None:
        if outline_xy is None:
            self.walls.setData([], [])
        else:
            self.walls.setData(outline_xy[:, 0], outline_xy[:, 1], connect="finite")
            view = self.plot.getPlotItem().getViewBox()
            view.autoRange(items=[self.walls], padding=0.05)  # frame the room once on connect

    def fit(self) -> None:
        self.follow.setChecked(False)
        self.plot.getPlotItem().getViewBox().autoRange(padding=0.05)

    def draw(self, model: SessionModel) -> None:
        update = model.latest
        if update is None:
            return
        layers = ((self.slam, model.slam), (self.odom, model.odom), (self.truth, model.truth))
        for layer, trajectory in layers:
            if self._drawn_lengths.get(id(layer)) != len(trajectory):  # decimated: often unchanged
                self._drawn_lengths[id(layer)] = len(trajectory)
                xy = trajectory.xy
                layer.setData(xy[:, 0], xy[:, 1])
        self.grid.draw(update.result.grid)
        self._draw_landmarks(update)
        self._draw_surveyed(update.surveyed_xy if isinstance(update, LandmarkLogUpdate) else None)
        self._draw_lines(update)
        self._draw_robot(update)
        self._draw_backend(update)
        if self.follow.isChecked():
            self._centre_on(update.result.pose.x_m, update.result.pose.y_m)

    def _draw_landmarks(self, update: FrameUpdate) -> None:
        result = update.result
        lms = result.landmarks
        self.landmarks.setData(x=[lm.x_m for lm in lms], y=[lm.y_m for lm in lms])
        self.rings.setData(*geometry.landmark_rings(lms), connect="finite")
        self.lm_ellipses.setData(*geometry.landmark_ellipses(lms), connect="finite")
        obs = result.observations
        obs_xy = np.array([(o.x_m, o.y_m) for o in obs]).reshape(-1, 2)
        self.observations.setData(x=obs_xy[:, 0], y=obs_xy[:, 1])
        self.gates.setData(*geometry.circles(obs_xy, np.array([o.radius_m for o in obs])), connect="finite")
        where = {lm.landmark_id: (lm.x_m, lm.y_m) for lm in lms}
        matched = [(o.x_m, o.y_m, *where[o.landmark_id]) for o in obs if o.landmark_id in where]
        pairs = np.array(matched).reshape(-1, 4)
        self.links.setData(*geometry.pair_lines(pairs[:, :2], pairs[:, 2:]), connect="finite")

    def _draw_surveyed(self, xy: np.ndarray | None) -> None:
        """The surveyed landmarks, and their legend entry while there are any."""
        shown = xy is not None and len(xy) > 0
        if shown:
            self.surveyed.setData(x=xy[:, 0], y=xy[:, 1])  # type: ignore[index]
        elif self._surveyed_shown:
            self.surveyed.setData(x=[], y=[])
        self._surveyed_shown = shown
        self._show_legend(surveyed=shown)

    def _draw_lines(self, update: FrameUpdate) -> None:
        lines = update.result.line_landmarks
        if lines == self._drawn_lines:  # frozen records: equal when the filter did not touch them
            return
        self._drawn_lines = lines
        self.line_segments.setData(*geometry.line_segments(lines), connect="finite")
        self.line_bands.setData(*geometry.line_bands(lines), connect="finite")

    def _draw_robot(self, update: FrameUpdate) -> None:
        pose = update.result.pose
        self.robot.setData(*geometry.robot_marker(pose), connect="finite")
        outline = geometry.ellipse(pose.x_m, pose.y_m, np.asarray(update.result.pose_cov)[:2, :2])
        self.robot_ellipse.setData(*geometry.join([] if outline is None else [outline]), connect="finite")
        if update.truth is not None:
            self.truth_robot.setData(*geometry.robot_marker(update.truth, 0.2), connect="finite")

    def _draw_backend(self, update: FrameUpdate) -> None:
        view = update.result.backend
        self.particle_layer.draw(view)
        self.graph_layer.draw(view)
        self.quality.show_view(view)
        if self.quality.isVisible() and self.quality.text() != self._quality_text:
            self._quality_text = self.quality.text()
            self._place_quality()
        self._show_legend(backend="ekf" if view is None else view.backend)

    def show_source_legend(self, landmark_log: bool) -> None:
        """The legend for a landmark log or, with False, the usual one."""
        self._show_legend(landmark_log=landmark_log)

    def _show_legend(self, **changes: object) -> None:
        self._legend_choice = replace(self._legend_choice, **changes)  # type: ignore[arg-type]
        self.map_legend.show(entries(self, self._legend_choice))

    def _place_quality(self) -> None:
        """Bottom-right over the map, above the x axis (the legend keeps the top), wrapped when narrow."""
        label = self.quality
        label.ensurePolished()  # the warning style is bold: measure with it
        available = max(200, int(0.6 * self.plot.width()))  # the legend keeps the top-left
        natural = label.fontMetrics().horizontalAdvance(label.text()) + 20
        width = min(natural, available)
        label.setWordWrap(natural > available)
        label.setFixedWidth(width)
        label.setFixedHeight(label.heightForWidth(width) if natural > available else label.sizeHint().height())
        label.move(self.plot.width() - width - 12, max(10, self.plot.height() - label.height() - 48))
        label.raise_()

    def resizeEvent(self, event: QResizeEvent) -> None:  # noqa: N802 - Qt override
        super().resizeEvent(event)
        self._place_quality()

    def _clicked(self, event: object) -> None:
        if self.graph_layer.view is None:
            return
        view = self.plot.getPlotItem().getViewBox()
        point = view.mapSceneToView(event.scenePos())  # type: ignore[attr-defined]
        pixel_w, pixel_h = view.viewPixelSize()
        index = self.graph_layer.pick(point.x(), point.y(), PICK_PIXELS * max(pixel_w, pixel_h))
        if index >= 0:
            self.closure_clicked.emit(index)

    def _centre_on(self, x_m: float, y_m: float) -> None:
        view = self.plot.getPlotItem().getViewBox()
        (x0, x1), (y0, y1) = view.viewRange()
        half_w, half_h = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
        # setRange is not a manual change, so following stays on.
        view.setRange(xRange=(x_m - half_w, x_m + half_w), yRange=(y_m - half_h, y_m + half_h), padding=0.0)
