"""g2o pose graphs: write-then-read round trips on tmp_path, and reading into core.pose_graph."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.pose_graph import Edge, PoseGraph, disable_edge, from_poses
from core.records import Pose2D
from drivers.logs.g2o import G2oReader
from drivers.logs.g2o_write import pose_graph_from_records, read_pose_graph, write_g2o
from drivers.logs.records import GraphEdge, GraphVertex

INTEL = Path(__file__).resolve().parents[3].parent / "shared" / "data" / "posegraphs" / "intel.g2o"


def small_graph() -> PoseGraph:
    rng = np.random.default_rng(5)
    poses = rng.uniform([-3, -3, -3.1], [3, 3, 3.1], size=(5, 3))
    info = np.array([[400.0, 12.5, -3.0], [12.5, 300.0, 0.1], [-3.0, 0.1, 1e4 / 3.0]])
    edges = [Edge(k, k + 1, Pose2D(*map(float, rng.normal(size=3))), info, "odom") for k in range(4)]
    edges += [Edge(4, 0, Pose2D(0.1 / 3.0, -2.0, 3.0), info * 0.5, "loop"), Edge(3, 1, Pose2D(1, 2, 0.5), info, "loop")]
    return from_poses(poses, edges)


def assert_same_graph(a: PoseGraph, b: PoseGraph) -> None:
    np.testing.assert_array_equal(a.poses, b.poses)
    assert len(a.edges) == len(b.edges)
    for x, y in zip(a.edges, b.edges, strict=True):
        assert (x.i, x.j, x.measurement, x.kind, x.enabled) == (y.i, y.j, y.measurement, y.kind, y.enabled)
        np.testing.assert_array_equal(x.information, y.information)


def test_write_then_read_gives_back_the_same_graph_exactly(tmp_path: Path) -> None:
    graph = small_graph()
    write_g2o(tmp_path / "g.g2o", graph)
    back = read_pose_graph(tmp_path / "g.g2o")
    assert back.node_ids == (0, 1, 2, 3, 4)
    assert_same_graph(back.graph, graph)


def test_lines_are_g2o_with_the_upper_triangle_and_a_fixed_gauge(tmp_path: Path) -> None:
    write_g2o(tmp_path / "g.g2o", small_graph())
    lines = (tmp_path / "g.g2o").read_text().splitlines()
    assert lines[0].startswith("VERTEX_SE2 0 ") and lines[5] == "FIX 0"
    tokens = lines[6].split()
    assert tokens[:3] == ["EDGE_SE2", "0", "1"] and len(tokens) == 12
    assert [float(t) for t in tokens[6:]] == [400.0, 12.5, -3.0, 300.0, 0.1, 1e4 / 3.0]
    with G2oReader(tmp_path / "g.g2o") as reader:
        assert sum(1 for _ in reader.messages()) == 5 + 6
        assert reader.ignored == {"FIX": 1}


def test_a_disabled_edge_is_written_as_a_comment_and_left_out_on_reading(tmp_path: Path) -> None:
    graph = disable_edge(small_graph(), 4)
    write_g2o(tmp_path / "g.g2o", graph)
    assert "# DISABLED EDGE_SE2 4 0 " in (tmp_path / "g.g2o").read_text()
    back = read_pose_graph(tmp_path / "g.g2o").graph
    assert len(back.edges) == 5
    assert_same_graph(back, PoseGraph(graph.poses, graph.edges[:4] + graph.edges[5:]))


def test_records_become_a_graph_ordered_by_id_with_loops_told_from_odometry() -> None:
    info = np.eye(3)
    records = [GraphVertex(20, Pose2D(2, 0, 0)), GraphEdge(10, 11, Pose2D(1, 0, 0), info),
               GraphVertex(10, Pose2D(0, 0, 0)), GraphVertex(11, Pose2D(1, 0, 0)),
               GraphEdge(11, 20, Pose2D(1, 0, 0), info), GraphEdge(20, 10, Pose2D(-2, 0, 0), info)]
    graph, ids = pose_graph_from_records(records)
    assert ids == (10, 11, 20)
    assert [(e.i, e.j, e.kind) for e in graph.edges] == [(0, 1, "odom"), (1, 2, "loop"), (2, 0, "loop")]
    assert graph.pose(2) == Pose2D(2.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="no VERTEX_SE2"):
        pose_graph_from_records([GraphVertex(0, Pose2D(0, 0, 0)), GraphEdge(0, 1, Pose2D(1, 0, 0), info)])


@pytest.mark.skipif(not INTEL.is_file(), reason=f"{INTEL} not found")
def test_intel_reads_and_round_trips(tmp_path: Path) -> None:
    graph = read_pose_graph(INTEL).graph
    assert graph.node_count == 943 and len(graph.edges) == 1837
    assert sum(e.kind == "loop" for e in graph.edges) == 895
    write_g2o(tmp_path / "intel.g2o", graph)
    assert_same_graph(read_pose_graph(tmp_path / "intel.g2o").graph, graph)
