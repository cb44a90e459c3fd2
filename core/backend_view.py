"""What a scan-matching backend shows besides its pose and grid: match quality, particles, paths."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class BackendView:
    backend: str  # "hector", "rbpf" or "graph"
    match_score: float  # mean map value at the scan's endpoints after matching, 0..1
    degeneracy: float  # 0 well constrained .. 1 the scan fixes no translation along some direction
    degenerate: bool  # above the warning threshold: the map may drift along the unconstrained direction
    matched: bool  # False when the last scan could not be matched (too few returns, empty map)
    map_updates: int
    particles: NDArray[np.float64] | None = None  # (N, 3) x, y, yaw of every particle (rbpf)
    weights: NDArray[np.float64] | None = None  # (N,) normalised
    best_path: NDArray[np.float64] | None = None  # (M, 3) the best particle's poses at its updates
    neff: float = float("nan")
    # graph: the pose graph as drawn, and the last optimisation's residual (chi-square)
    graph_nodes: NDArray[np.float64] | None = None  # (N, 3) optimised keyframe poses
    graph_edges: NDArray[np.int64] | None = None  # (E, 2) node indices
    graph_edge_kinds: NDArray[np.uint8] | None = None  # (E,) EDGE_ODOM, EDGE_LOOP or EDGE_REJECTED
    residual_before: float = float("nan")
    residual_after: float = float("nan")


EDGE_ODOM, EDGE_LOOP, EDGE_REJECTED = 0, 1, 2
