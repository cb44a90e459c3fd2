"""The optimiser on the public g2o benchmarks intel.g2o and manhattanOlson3500.g2o (../shared/data/posegraphs).

Marked `accuracy`; skipped with a reason when the files are absent. The reference "best" chi2 is computed
here by a long run (Gauss-Newton with line search and Levenberg-Marquardt, no relative tolerance, up to
200 solves, the lower of the two). Measured on the 2-core machine: intel 1331.50 -> 546.461 (best 546.461),
manhattanOlson3500 69142.9 -> 146.077 (best 146.077).
"""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from core.pose_graph import OptimiseParams, PoseGraph, optimise
from drivers.logs.g2o_write import read_pose_graph

pytestmark = pytest.mark.accuracy
POSEGRAPHS = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "posegraphs"


def best_chi2(graph: PoseGraph) -> float:
    long_runs = [OptimiseParams(method=m, rel_tol=0.0, step_tol=0.0, max_iterations=200) for m in ("gn", "lm")]
    return min(optimise(graph, p)[1].chi2_final for p in long_runs)


def load(name: str) -> PoseGraph:
    path = POSEGRAPHS / name
    if not path.is_file():
        pytest.skip(f"{path} not found")
    return read_pose_graph(path).graph


def test_intel_converges_in_20_iterations_to_within_1_percent_of_the_best_in_1_s() -> None:
    graph = load("intel.g2o")
    runs = [optimise(PoseGraph(graph.poses, graph.edges), OptimiseParams(max_iterations=20))[1] for _ in range(3)]
    report = runs[0]
    assert report.converged and report.iterations <= 20
    assert report.chi2_final <= 1.01 * best_chi2(graph)
    assert report.chi2_final < 0.5 * report.chi2_initial
    assert statistics.median(r.wall_s for r in runs) <= 1.0  # the median of 3, the figure `slamdesk bench` shows


def test_manhattan_olson_3500_converges_from_odometry() -> None:
    graph = load("manhattanOlson3500.g2o")
    result, report = optimise(graph, OptimiseParams(max_iterations=50))
    assert report.converged
    assert report.chi2_final <= 1.01 * best_chi2(graph)
    assert report.chi2_final < 0.01 * report.chi2_initial
    assert result.node_count == 3500
