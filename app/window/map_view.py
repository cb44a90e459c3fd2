"""The map in the world (start) frame: landmarks, re-detection rings, gates, ellipses, trajectories.

Every layer is one pyqtgraph curve created once and updated with setData; the
shapes come from `geometry` as NaN-separated polylines.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Signal
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QPushButton, QVBoxLayout, QWidget

from app.window import geometry
from app.window.model import SessionModel
from app.window.records import FrameUpdate

DASH = pg.QtCore.Qt.PenStyle.DashLine
DOT = pg.QtCore.Qt.PenStyle.DotLine


class MapView(QWidget):
    follow_changed = Signal(bool)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.plot = pg.PlotWidget()
        item = self.plot.getPlotItem()
        item.setAspectLocked(True)
        item.showGrid(x=True, y=True, alpha=0.2)
        item.setLabel("bottom", "x (m, start frame)")
        item.setLabel("left", "y (m)")
        item.addLegend(offset=(8, 8), labelTextSize="8pt")
        self._make_layers(item)
        self.follow = QCheckBox("Follow robot")
        self.show_truth = QCheckBox("Ground truth")
        self.show_truth.setChecked(True)
        self.show_truth.toggled.connect(self._apply_truth_visibility)
        self.follow.toggled.connect(self.follow_changed)
        self.reset_button = QPushButton("Fit map")
        self.reset_button.clicked.connect(self.fit)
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

        self.walls = curve((110, 110, 110), 1.0, name="walls (truth)", z=-10)
        # A wide translucent underlay, so the SLAM line on top of it stays visible.
        self.truth = curve((60, 220, 90, 140), 5.0, name="ground truth", z=1)
        self.odom = curve((255, 170, 40), 1.5, DASH, name="dead reckoning", z=2)
        self.slam = curve((80, 170, 255), 2.0, name="SLAM", z=3)
        self.gates = curve((255, 255, 120, 170), 1.0, DASH, name="association radius", z=4)
        self.links = curve((255, 255, 120, 220), 1.0, z=5)
        self.rings = curve((255, 90, 90, 150), 1.0, name="re-detections", z=6)
        self.lm_ellipses = curve((255, 140, 220), 1.0, name="2σ ellipses", z=7)
        self.landmarks = dots("o", 6, pg.mkBrush(255, 40, 40), None, "landmarks", 8)
        self.observations = dots("x", 8, pg.mkBrush(255, 255, 120), pg.mkPen(255, 255, 120), "observations", 9)
        self.truth_robot = curve((60, 220, 90), 1.5, z=10)
        self.robot_ellipse = curve((80, 170, 255), 1.5, DASH, z=11)
        self.robot = curve((255, 255, 255), 2.5, name="robot", z=12)
        self._drawn_lengths: dict[int, int] = {}

    def _build_layout(self) -> None:
        bar = QHBoxLayout()
        for widget in (self.follow, self.show_truth, self.reset_button):
            bar.addWidget(widget)
        bar.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(bar)
        layout.addWidget(self.plot, 1)

    def _apply_truth_visibility(self, visible: bool) -> None:
        for layer in (self.walls, self.truth, self.truth_robot):
            layer.setVisible(visible)

    def clear(self) -> None:
        """Forget what was drawn (a new session starts)."""
        self._drawn_lengths.clear()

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
        self._draw_landmarks(update)
        self._draw_robot(update)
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

    def _draw_robot(self, update: FrameUpdate) -> None:
        pose = update.result.pose
        self.robot.setData(*geometry.robot_marker(pose), connect="finite")
        outline = geometry.ellipse(pose.x_m, pose.y_m, np.asarray(update.result.pose_cov)[:2, :2])
        self.robot_ellipse.setData(*geometry.join([] if outline is None else [outline]), connect="finite")
        if update.truth is not None:
            self.truth_robot.setData(*geometry.robot_marker(update.truth, 0.2), connect="finite")

    def _centre_on(self, x_m: float, y_m: float) -> None:
        view = self.plot.getPlotItem().getViewBox()
        (x0, x1), (y0, y1) = view.viewRange()
        half_w, half_h = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
        # setRange is not a manual change, so following stays on.
        view.setRange(xRange=(x_m - half_w, x_m + half_w), yRange=(y_m - half_h, y_m + half_h), padding=0.0)
