"""Map layers for the scan backends: rbpf particles and best path, the pose graph and its closures.

Each layer is a handful of pyqtgraph items made once and updated in place
with setData; a layer redraws only when its arrays are new (the records are
frozen, so the same array object means the same data).
"""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from numpy.typing import NDArray

from core.backend_view import EDGE_LOOP, EDGE_ODOM, EDGE_REJECTED, BackendView

PARTICLE_RGB = (255, 110, 255)
BEST_PATH_RGB = (190, 120, 255)
NODE_RGB = (235, 235, 235)
ODOM_EDGE_RGB = (120, 165, 225)
LOOP_EDGE_RGB = (255, 190, 0)
REJECTED_RGB = (150, 150, 150)
SELECTED_RGB = (255, 60, 60)
HEADING_M = 0.12
EMPTY = np.zeros(0)


def _curve(plot: pg.PlotItem, pen: object, z: float) -> pg.PlotCurveItem:
    curve = pg.PlotCurveItem(pen=pen, connect="finite")
    curve.setZValue(z)
    plot.addItem(curve)
    return curve


def particle_sizes(weights: NDArray[np.float64] | None, count: int, small: float = 4.0,
                   large: float = 12.0) -> NDArray[np.float64]:
    """Marker sizes in pixels, by weight relative to the heaviest particle."""
    if weights is None or len(weights) != count or count == 0:
        return np.full(count, small)
    w = np.asarray(weights, dtype=float)
    top = float(np.max(w))
    ratio = w / top if top > 0 and math.isfinite(top) else np.ones(count)
    return small + (large - small) * np.sqrt(np.clip(ratio, 0.0, 1.0))  # area grows with the weight


def headings(poses: NDArray[np.float64], length_m: float = HEADING_M) -> tuple[NDArray[np.float64], ...]:
    """A short tick from each pose along its yaw, as one NaN-separated polyline."""
    n = len(poses)
    x = np.empty(3 * n)
    y = np.empty(3 * n)
    x[0::3], y[0::3] = poses[:, 0], poses[:, 1]
    x[1::3] = poses[:, 0] + length_m * np.cos(poses[:, 2])
    y[1::3] = poses[:, 1] + length_m * np.sin(poses[:, 2])
    x[2::3] = y[2::3] = np.nan
    return x, y


def edge_segments(nodes: NDArray[np.float64], edges: NDArray[np.int64]) -> tuple[NDArray[np.float64], ...]:
    """Edges as one NaN-separated polyline between their nodes' positions."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    x = np.full(3 * len(edges), np.nan)
    y = np.full(3 * len(edges), np.nan)
    if len(edges):
        x[0::3], y[0::3] = nodes[edges[:, 0], 0], nodes[edges[:, 0], 1]
        x[1::3], y[1::3] = nodes[edges[:, 1], 0], nodes[edges[:, 1], 1]
    return x, y


class ParticleLayer:
    """Every particle (size by weight, with a heading tick) and the best particle's trajectory."""

    def __init__(self, plot: pg.PlotItem, z: float = 13.0) -> None:
        self.particles = pg.ScatterPlotItem(symbol="o", pen=None, brush=pg.mkBrush(*PARTICLE_RGB, 170))
        self.particles.setZValue(z + 0.5)
        plot.addItem(self.particles)
        self.headings = _curve(plot, pg.mkPen((*PARTICLE_RGB, 150), width=1.0), z)
        self.best_path = _curve(plot, pg.mkPen(BEST_PATH_RGB, width=2.0), z - 10.5)  # under the SLAM path
        self._drawn: object = None

    def draw(self, view: BackendView | None) -> None:
        if view is None or view.particles is None:
            self.clear()
            return
        if view.particles is self._drawn:
            return
        self._drawn = view.particles
        poses = np.asarray(view.particles).reshape(-1, 3)
        self.particles.setData(x=poses[:, 0], y=poses[:, 1], size=particle_sizes(view.weights, len(poses)))
        self.headings.setData(*headings(poses), connect="finite")
        path = np.zeros((0, 3)) if view.best_path is None else np.asarray(view.best_path).reshape(-1, 3)
        self.best_path.setData(path[:, 0], path[:, 1])

    def clear(self) -> None:
        if self._drawn is None:
            return
        self._drawn = None
        self.particles.setData(x=EMPTY, y=EMPTY)
        for curve in (self.headings, self.best_path):
            curve.setData(EMPTY, EMPTY)


class GraphLayer:
    """Nodes, odometry edges, loop closures in another colour, rejected ones dashed grey, the selection."""

    def __init__(self, plot: pg.PlotItem, z: float = 2.5) -> None:
        dash = pg.QtCore.Qt.PenStyle.DashLine
        self.odom_edges = _curve(plot, pg.mkPen((*ODOM_EDGE_RGB, 200), width=1.0), z)
        self.rejected_edges = _curve(plot, pg.mkPen(REJECTED_RGB, width=1.5, style=dash), z + 0.1)
        self.loop_edges = _curve(plot, pg.mkPen(LOOP_EDGE_RGB, width=2.0), z + 0.2)
        self.selected_edge = _curve(plot, pg.mkPen(SELECTED_RGB, width=4.0), z + 0.3)
        self.nodes = pg.ScatterPlotItem(symbol="o", size=5, pen=None, brush=pg.mkBrush(*NODE_RGB, 220))
        self.nodes.setZValue(z + 0.4)
        plot.addItem(self.nodes)
        self.view: BackendView | None = None  # the graph drawn: picking and the closure list read it
        self.selected = -1

    def draw(self, view: BackendView | None) -> None:
        if view is None or view.graph_nodes is None or view.graph_edges is None:
            self.clear()
            return
        if self.view is not None and _same_graph(view, self.view):
            return
        self.view = view
        nodes = np.asarray(view.graph_nodes).reshape(-1, 3)
        edges = np.asarray(view.graph_edges).reshape(-1, 2)
        kinds = self.kinds()
        self.nodes.setData(x=nodes[:, 0], y=nodes[:, 1])
        for curve, kind in ((self.odom_edges, EDGE_ODOM), (self.loop_edges, EDGE_LOOP),
                            (self.rejected_edges, EDGE_REJECTED)):
            curve.setData(*edge_segments(nodes, edges[kinds == kind]), connect="finite")
        self._draw_selection()

    def kinds(self) -> NDArray[np.uint8]:
        view = self.view
        if view is None or view.graph_edges is None:
            return np.zeros(0, dtype=np.uint8)
        count = len(np.asarray(view.graph_edges).reshape(-1, 2))
        if view.graph_edge_kinds is None:
            return np.zeros(count, dtype=np.uint8)
        return np.asarray(view.graph_edge_kinds, dtype=np.uint8)

    def closures(self) -> list[tuple[int, int, int, bool]]:
        """(edge index, from node, to node, rejected) for every loop closure, accepted or rejected."""
        if self.view is None or self.view.graph_edges is None:
            return []
        edges = np.asarray(self.view.graph_edges).reshape(-1, 2)
        kinds = self.kinds()
        return [(int(i), int(edges[i, 0]), int(edges[i, 1]), bool(kinds[i] == EDGE_REJECTED))
                for i in np.flatnonzero((kinds == EDGE_LOOP) | (kinds == EDGE_REJECTED))]

    def select(self, edge_index: int) -> None:
        self.selected = edge_index
        self._draw_selection()

    def _draw_selection(self) -> None:
        view = self.view
        if view is None or view.graph_nodes is None or view.graph_edges is None or self.selected < 0:
            self.selected_edge.setData(EMPTY, EMPTY)
            return
        edges = np.asarray(view.graph_edges).reshape(-1, 2)
        if self.selected >= len(edges):
            self.selected_edge.setData(EMPTY, EMPTY)
            return
        nodes = np.asarray(view.graph_nodes).reshape(-1, 3)
        self.selected_edge.setData(*edge_segments(nodes, edges[self.selected:self.selected + 1]), connect="finite")

    def pick(self, x_m: float, y_m: float, tolerance_m: float) -> int:
        """The loop closure nearest (x, y) within `tolerance_m`, or -1."""
        closures = self.closures()
        if not closures or self.view is None or self.view.graph_nodes is None:
            return -1
        nodes = np.asarray(self.view.graph_nodes).reshape(-1, 3)
        index = np.array([c[0] for c in closures])
        a = nodes[[c[1] for c in closures], :2]
        b = nodes[[c[2] for c in closures], :2]
        distance = _point_segment_distance(np.array([x_m, y_m]), a, b)
        best = int(np.argmin(distance))
        return int(index[best]) if distance[best] <= tolerance_m else -1

    def clear(self) -> None:
        if self.view is None:
            return
        self.view = None
        self.selected = -1
        self.nodes.setData(x=EMPTY, y=EMPTY)
        for curve in (self.odom_edges, self.loop_edges, self.rejected_edges, self.selected_edge):
            curve.setData(EMPTY, EMPTY)


def _same(a: object, b: object) -> bool:
    if a is b:
        return True
    if a is None or b is None:
        return False
    x, y = np.asarray(a), np.asarray(b)
    return x.shape == y.shape and bool(np.array_equal(x, y))


def _same_graph(a: BackendView, b: BackendView) -> bool:
    """The graph backend builds new arrays each frame; the graph itself changes only at keyframes."""
    return _same(a.graph_nodes, b.graph_nodes) and _same(a.graph_edges, b.graph_edges) \
        and _same(a.graph_edge_kinds, b.graph_edge_kinds)


def _point_segment_distance(p: NDArray[np.float64], a: NDArray[np.float64],
                            b: NDArray[np.float64]) -> NDArray[np.float64]:
    ab = b - a
    length2 = np.sum(ab * ab, axis=1)
    t = np.where(length2 > 0, np.sum((p - a) * ab, axis=1) / np.where(length2 > 0, length2, 1.0), 0.0)
    closest = a + np.clip(t, 0.0, 1.0)[:, None] * ab
    return np.asarray(np.hypot(*(closest - p).T))
