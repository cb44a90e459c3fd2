"""Accuracy metrics against ground truth, all in the start frame of each trajectory.

Trajectories are (N, 3) arrays of x, y, yaw sampled at the same times. Each
is re-expressed relative to its own first pose (`to_start_frame`): no
alignment is fitted, so a heading that goes wrong after the first frame counts.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from core.records import Pose2D

Trajectory = NDArray[np.float64]


def to_start_frame(poses: list[Pose2D]) -> Trajectory:
    if not poses:
        return np.zeros((0, 3))
    origin = poses[0]
    rel = [p.relative_to(origin) for p in poses]
    out = np.array([[p.x_m, p.y_m, p.yaw_rad] for p in rel])
    out[:, 2] = np.unwrap(out[:, 2])
    return out


def ate_rmse_m(estimate: Trajectory, truth: Trajectory) -> float:
    """Root mean square position error over all samples."""
    if len(truth) == 0:
        return math.nan
    d = estimate[:, :2] - truth[:, :2]
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def heading_err_pct(estimate: Trajectory, truth: Trajectory, min_turn_deg: float = 30.0) -> float:
    """Seed 000's figure: mean |estimated - true cumulative turn| / |true cumulative turn| x 100.

    Only samples where the true cumulative turn is at least `min_turn_deg`
    count, so the ratio is not dominated by dividing by almost nothing.
    """
    true_turn = truth[:, 2] - truth[0, 2]
    est_turn = estimate[:, 2] - estimate[0, 2]
    use = np.abs(true_turn) >= math.radians(min_turn_deg)
    if not np.any(use):
        return math.nan
    return float(np.mean(np.abs(est_turn[use] - true_turn[use]) / np.abs(true_turn[use])) * 100.0)


def nees(estimate: Trajectory, truth: Trajectory, covariances: NDArray[np.float64]) -> NDArray[np.float64]:
    """Normalised estimation error squared of the robot pose per sample (3 DOF)."""
    e = estimate - truth
    e[:, 2] = (e[:, 2] + math.pi) % (2 * math.pi) - math.pi
    return np.einsum("ni,ni->n", e, np.linalg.solve(covariances, e[..., None])[..., 0])  # type: ignore[no-any-return]


def landmark_errors_m(estimated_xy: NDArray[np.float64], truth_xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from each estimated landmark to the nearest true spike feature."""
    if len(estimated_xy) == 0 or len(truth_xy) == 0:
        return np.zeros(0)
    d = np.linalg.norm(estimated_xy[:, None, :] - truth_xy[None, :, :], axis=2)
    return d.min(axis=1)  # type: ignore[no-any-return]
