"""g2o 2D pose graphs to and from `core.pose_graph.PoseGraph`.

`write_g2o` writes `VERTEX_SE2 id x y theta`, a `FIX 0` line for the gauge node, and
`EDGE_SE2 i j dx dy dtheta I11 I12 I13 I22 I23 I33` (the information's upper triangle, row
by row), with every float in its shortest exact form so that a read gives back the same
numbers. Node ids are the graph's node indices. A disabled (rejected) edge is written as a
`# DISABLED EDGE_SE2 ...` comment: g2o tools and `G2oReader` skip it, a person can see it.

`read_pose_graph` / `pose_graph_from_records` turn `G2oReader` records into a graph: nodes are
ordered by id (the smallest id is node 0, the gauge), and an edge is a loop closure unless it
joins consecutive ids.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from core.pose_graph import Edge, EdgeKind, PoseGraph, from_poses
from drivers.logs.g2o import G2oReader
from drivers.logs.records import GraphEdge, GraphVertex

_UPPER = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


class G2oGraph(NamedTuple):
    """A graph read from g2o and the file's id of each node index."""

    graph: PoseGraph
    node_ids: tuple[int, ...]


def pose_graph_from_records(records: Iterable[GraphVertex | GraphEdge]) -> G2oGraph:
    """Vertices and edges (in any order) as a graph; an edge to an unknown vertex is a ValueError."""
    vertices: dict[int, GraphVertex] = {}
    edges: list[GraphEdge] = []
    for record in records:
        if isinstance(record, GraphVertex):
            vertices[record.node_id] = record
        else:
            edges.append(record)
    ids = tuple(sorted(vertices))
    index = {node_id: n for n, node_id in enumerate(ids)}
    graph_edges = []
    for e in edges:
        if e.from_id not in index or e.to_id not in index:
            raise ValueError(f"EDGE_SE2 {e.from_id} {e.to_id}: no VERTEX_SE2 with that id")
        kind: EdgeKind = "odom" if e.to_id == e.from_id + 1 else "loop"
        graph_edges.append(Edge(index[e.from_id], index[e.to_id], e.delta, e.information, kind))
    return G2oGraph(from_poses([vertices[k].pose for k in ids], graph_edges), ids)


def read_pose_graph(path: Path, lenient: bool = False) -> G2oGraph:
    """A g2o file (plain, .bz2 or .gz) as a pose graph."""
    with G2oReader(Path(path), lenient) as reader:
        return pose_graph_from_records(reader.messages())


def _edge_line(edge: Edge) -> str:
    z = edge.measurement
    info = np.asarray(edge.information)
    values = [z.x_m, z.y_m, z.yaw_rad] + [float(info[r, c]) for r, c in _UPPER]
    return f"EDGE_SE2 {edge.i} {edge.j} " + " ".join(repr(float(v)) for v in values)


def write_g2o(path: Path, graph: PoseGraph) -> None:
    """The graph as a g2o file (see the module docstring)."""
    with Path(path).open("w", encoding="utf-8") as f:
        for n, (x, y, yaw) in enumerate(graph.poses):
            f.write(f"VERTEX_SE2 {n} {float(x)!r} {float(y)!r} {float(yaw)!r}\n")
        if graph.node_count:
            f.write("FIX 0\n")
        for edge in graph.edges:
            f.write(("" if edge.enabled else "# DISABLED ") + _edge_line(edge) + "\n")
