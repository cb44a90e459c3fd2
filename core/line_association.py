"""Association of observed lines with mapped line landmarks: a Mahalanobis gate plus hard caps.

Infinite lines carry no position along the wall, so the gate is on the
robot-frame innovation (rho, alpha) with the filter's own covariance. The caps
on |d alpha| and |d rho| keep a confident but wrong filter from merging two
parallel walls. Greedy: the smallest distance first, each landmark used once.
"""

from __future__ import annotations

import numpy as np

from core.ekf import EkfState, Measurement, predict_measurement
from core.lines import LineFeature
from core.params import LineParams
from core.records import wrap_angle


def line_measurement(index: int, feature: LineFeature) -> Measurement:
    R = np.diag([feature.sigma_rho_m**2, feature.sigma_alpha_rad**2])
    return Measurement(index, "line", np.array([feature.rho_m, feature.alpha_rad]), R)


def associate_lines(state: EkfState, features: tuple[LineFeature, ...], line_indices: list[int],
                    params: LineParams) -> tuple[int, ...]:
    """For each observed line, the state index of the mapped line it matches, or -1."""
    k, m = len(features), len(line_indices)
    if k == 0 or m == 0:
        return tuple(-1 for _ in features)
    cost = np.full((k, m), np.inf)
    for i, feature in enumerate(features):
        for j, index in enumerate(line_indices):
            meas = line_measurement(index, feature)
            expected, H_pose, H_line = predict_measurement(state, meas)
            d_rho = meas.z[0] - expected[0]
            d_alpha = wrap_angle(float(meas.z[1] - expected[1]))
            if abs(d_rho) > params.max_rho_diff_m or abs(d_alpha) > params.max_alpha_diff_rad:
                continue
            a = 3 + 2 * index
            J = np.hstack([H_pose, H_line])
            block = np.ix_([0, 1, 2, a, a + 1], [0, 1, 2, a, a + 1])
            S = J @ state.P[block] @ J.T + meas.R
            y = np.array([d_rho, d_alpha])
            d2 = float(y @ np.linalg.solve(S, y))
            if d2 <= params.gate_chi2:
                cost[i, j] = d2
    chosen = [-1] * k
    used: set[int] = set()
    for flat in np.argsort(cost, axis=None):
        i, j = divmod(int(flat), m)
        if not np.isfinite(cost[i, j]):
            break
        if chosen[i] >= 0 or j in used:
            continue
        chosen[i] = line_indices[j]
        used.add(j)
    return tuple(chosen)
