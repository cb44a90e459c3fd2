"""Pose-graph optimiser time on intel.g2o from ../shared/data/posegraphs, when that file is there."""

from __future__ import annotations

import logging
import statistics
from pathlib import Path

from core.pose_graph import OptimiseParams, PoseGraph, optimise
from drivers.logs.g2o_write import read_pose_graph

log = logging.getLogger(__name__)
INTEL = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "posegraphs" / "intel.g2o"


def run(path: Path = INTEL, repeats: int = 3) -> dict[str, float]:
    """`graph_intel_g2o_s`: median wall seconds of `optimise` from the file's initial guess to convergence
    (file reading excluded), and `graph_intel_g2o_iterations`."""
    if not path.is_file():
        log.info("%s not found: graph_intel_g2o_s skipped", path)
        return {}
    graph = read_pose_graph(path).graph
    # A fresh graph each time, so that every run also pays for turning the edge records into arrays.
    reports = [optimise(PoseGraph(graph.poses, graph.edges), OptimiseParams())[1] for _ in range(repeats)]
    if not all(r.converged for r in reports):
        log.warning("intel.g2o did not converge in %d iterations", reports[0].iterations)
    return {
        "graph_intel_g2o_s": round(statistics.median(r.wall_s for r in reports), 4),
        "graph_intel_g2o_iterations": float(reports[0].iterations),
    }
