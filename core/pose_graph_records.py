"""Immutable pose-graph records: `Edge` and `PoseGraph`, and helpers that make new graphs.

A graph never changes: adding, disabling or re-enabling an edge, or moving the nodes,
returns a new `PoseGraph` that shares the untouched parts with the old one. Node poses
are an (N, 3) read-only array of `(x_m, y_m, yaw_rad)` rows in the world frame; node 0
is the gauge that the optimiser holds fixed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from core.records import Pose2D, frozen_array

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
EdgeKind = Literal["odom", "loop"]
EDGE_KINDS: tuple[str, ...] = ("odom", "loop")


@dataclass(frozen=True, slots=True, eq=False)
class Edge:
    """Node `j` seen from node `i`: `measurement` is X_i^-1 X_j, `information` its 3x3 inverse covariance.

    `kind` tells odometry from loop closures (the robust kernel and the window use it);
    a disabled edge stays in the graph, so it can be re-enabled, but the optimiser and
    `chi2` ignore it. Equality is identity (the information is an array).
    """

    i: int
    j: int
    measurement: Pose2D
    information: FloatArray
    kind: EdgeKind = "odom"
    enabled: bool = True

    def __post_init__(self) -> None:
        if self.i < 0 or self.j < 0 or self.i == self.j:
            raise ValueError(f"edge {self.i}->{self.j}: needs two different non-negative node indices")
        if self.kind not in EDGE_KINDS:
            raise ValueError(f"edge {self.i}->{self.j}: kind {self.kind!r} is not one of {', '.join(EDGE_KINDS)}")
        z = self.measurement
        if not all(math.isfinite(v) for v in (z.x_m, z.y_m, z.yaw_rad)):
            raise ValueError(f"edge {self.i}->{self.j}: measurement is not finite")
        info = np.asarray(self.information, dtype=float)
        if info.shape != (3, 3) or not np.all(np.isfinite(info)):
            raise ValueError(f"edge {self.i}->{self.j}: information must be a finite 3x3 matrix")
        if not np.allclose(info, info.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(info).max()))):
            raise ValueError(f"edge {self.i}->{self.j}: information is not symmetric")
        object.__setattr__(self, "information", frozen_array(info))


class EdgeArrays(NamedTuple):
    """The enabled edges as arrays, in graph order: what the vectorised optimiser works on."""

    edge_index: IntArray  # position of each row in `PoseGraph.edges`
    i: IntArray
    j: IntArray
    z: FloatArray  # (E, 3) measurements
    info: FloatArray  # (E, 3, 3)
    loop: NDArray[np.bool_]  # True for loop closures


@dataclass(frozen=True, eq=False)
class PoseGraph:
    """Node poses (N, 3) and the edges between them. Equality is identity (arrays inside)."""

    poses: FloatArray
    edges: tuple[Edge, ...] = ()

    def __post_init__(self) -> None:
        poses = np.array(self.poses, dtype=float, copy=True).reshape(-1, 3)
        if not np.all(np.isfinite(poses)):
            raise ValueError("pose graph: node poses must be finite")
        object.__setattr__(self, "poses", frozen_array(poses))
        object.__setattr__(self, "edges", tuple(self.edges))
        n = len(poses)
        for edge in self.edges:
            if not isinstance(edge, Edge):
                raise ValueError(f"pose graph: {edge!r} is not an Edge")
            if edge.i >= n or edge.j >= n:
                raise ValueError(f"edge {edge.i}->{edge.j}: the graph has only {n} nodes")

    @property
    def node_count(self) -> int:
        return len(self.poses)

    def pose(self, index: int) -> Pose2D:
        x, y, yaw = (float(v) for v in self.poses[index])
        return Pose2D(x, y, yaw)

    def node_poses(self) -> tuple[Pose2D, ...]:
        return tuple(Pose2D(float(x), float(y), float(t)) for x, y, t in self.poses)

    @cached_property
    def arrays(self) -> EdgeArrays:
        """The enabled edges as arrays (computed once per graph; the graph is immutable)."""
        rows = [(k, e) for k, e in enumerate(self.edges) if e.enabled]
        z = np.array([[e.measurement.x_m, e.measurement.y_m, e.measurement.yaw_rad] for _, e in rows], dtype=float)
        info = np.array([e.information for _, e in rows], dtype=float)
        return EdgeArrays(
            edge_index=frozen_array(np.array([k for k, _ in rows], dtype=np.intp)),
            i=frozen_array(np.array([e.i for _, e in rows], dtype=np.intp)),
            j=frozen_array(np.array([e.j for _, e in rows], dtype=np.intp)),
            z=frozen_array(z.reshape(-1, 3)),
            info=frozen_array(info.reshape(-1, 3, 3)),
            loop=frozen_array(np.array([e.kind == "loop" for _, e in rows], dtype=bool)),
        )


def pose_row(pose: Pose2D) -> FloatArray:
    return np.array([pose.x_m, pose.y_m, pose.yaw_rad], dtype=float)


def from_poses(poses: Sequence[Pose2D] | FloatArray, edges: Iterable[Edge] = ()) -> PoseGraph:
    """A graph from Pose2D records or an (N, 3) array, and its edges."""
    if isinstance(poses, np.ndarray):
        return PoseGraph(poses, tuple(edges))
    rows = np.array([pose_row(p) for p in poses], dtype=float).reshape(-1, 3)
    return PoseGraph(rows, tuple(edges))


def add_node(graph: PoseGraph, pose: Pose2D) -> PoseGraph:
    """A new graph with one more node, at index `graph.node_count`."""
    return PoseGraph(np.vstack([graph.poses, pose_row(pose)]), graph.edges)


def add_edge(graph: PoseGraph, edge: Edge) -> PoseGraph:
    """A new graph with `edge` appended (its index is `len(graph.edges)`)."""
    return PoseGraph(graph.poses, (*graph.edges, edge))


def add_edges(graph: PoseGraph, edges: Iterable[Edge]) -> PoseGraph:
    return PoseGraph(graph.poses, (*graph.edges, *edges))


def set_edge_enabled(graph: PoseGraph, index: int, enabled: bool) -> PoseGraph:
    """A new graph with edge `index` disabled (rejected) or enabled again."""
    if not 0 <= index < len(graph.edges):
        raise IndexError(f"edge {index}: the graph has {len(graph.edges)} edges")
    edges = list(graph.edges)
    edges[index] = dataclasses.replace(edges[index], enabled=enabled)
    return PoseGraph(graph.poses, tuple(edges))


def disable_edge(graph: PoseGraph, index: int) -> PoseGraph:
    return set_edge_enabled(graph, index, False)


def enable_edge(graph: PoseGraph, index: int) -> PoseGraph:
    return set_edge_enabled(graph, index, True)


def with_poses(graph: PoseGraph, poses: FloatArray) -> PoseGraph:
    """The same edges on new node poses (for example an optimised estimate)."""
    poses = np.asarray(poses, dtype=float)
    if poses.shape != graph.poses.shape:
        raise ValueError(f"pose graph: expected poses of shape {graph.poses.shape}, got {poses.shape}")
    return PoseGraph(poses, graph.edges)


def edge_indices(graph: PoseGraph, kind: EdgeKind | None = None) -> tuple[int, ...]:
    """Indices of the edges of one kind (all edges when `kind` is None)."""
    return tuple(k for k, e in enumerate(graph.edges) if kind is None or e.kind == kind)
