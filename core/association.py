"""Data association: seed 000's growing radius gate, or a Mahalanobis gate.

The seed's radius is r = k*dX + m*dTheta + l, capped. We count dX (metres
driven) and dTheta (degrees turned, absolute) since *that landmark was last
seen*: the radius models how far the dead-reckoning error can have carried the
robot relative to the landmark, and that error grows only while the landmark
is out of sight. Counting since the last correction would shrink every gate to
l at 30 Hz, so a landmark seen again after a turn would never be found.
dTheta is in degrees because the seed's Create reported degrees and its
m = 0.02 was tuned for them (0.02 m per degree).

Assignment is greedy nearest-neighbour: the closest (observation, landmark)
pair first, each used once, so two spikes never update one landmark.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.ekf import EkfState, innovation_covariances
from core.params import AssociationParams, EkfParams


def gate_radius(travel_m: float | NDArray[np.float64], turn_deg: float | NDArray[np.float64],
                params: AssociationParams) -> NDArray[np.float64]:
    """Seed 000 Eq. 1, r = k*dX + m*dTheta + l, capped at cap_m."""
    r = params.k * np.asarray(travel_m) + params.m * np.asarray(turn_deg) + params.l
    return np.minimum(r, params.cap_m)  # type: ignore[no-any-return]


@dataclass(frozen=True, slots=True)
class Association:
    """One observation's outcome: `landmark` is an index into the EKF landmarks, or -1."""

    landmark: int
    distance: float  # metres (radius gate) or squared Mahalanobis distance
    radius_m: float


def associate(
    ekf: EkfState,
    observations_xy: NDArray[np.float64],
    ranges_m: NDArray[np.float64],
    bearings_rad: NDArray[np.float64],
    since_seen_m: NDArray[np.float64],
    since_seen_deg: NDArray[np.float64],
    params: AssociationParams,
    ekf_params: EkfParams,
    landmark_indices: NDArray[np.int64] | None = None,
) -> tuple[Association, ...]:
    """Associate observations (world-frame points and their range/bearing) with the mapped landmarks.

    `since_seen_m` and `since_seen_deg` give, per landmark, the travel and the
    turn since it was last observed. `landmark_indices` restricts the search to
    those state landmarks (the point landmarks when lines share the state);
    the returned `landmark` is always a state index.
    """
    k = len(observations_xy)
    indices = np.arange(ekf.landmark_count) if landmark_indices is None else np.asarray(landmark_indices)
    m = indices.size
    radii = gate_radius(since_seen_m[indices], since_seen_deg[indices], params) if m else np.zeros(0)
    if m == 0 or k == 0:
        default_r = float(gate_radius(0.0, 0.0, params))
        return tuple(Association(-1, np.inf, default_r) for _ in range(k))
    landmarks = ekf.landmarks_xy()[indices]
    euclid = np.linalg.norm(observations_xy[:, None, :] - landmarks[None, :, :], axis=2)  # (k, m)
    if params.gate == "mahalanobis":
        cost = np.empty((k, m))
        for i in range(k):
            residual, S = innovation_covariances(ekf, float(ranges_m[i]), float(bearings_rad[i]), ekf_params)
            residual, S = residual[indices], S[indices]
            cost[i] = np.einsum("mi,mi->m", residual, np.linalg.solve(S, residual[..., None])[..., 0])
        allowed = cost <= params.mahalanobis_chi2
    else:
        cost = euclid
        allowed = euclid <= radii[None, :]
    chosen = np.full(k, -1)
    best_cost = np.full(k, np.inf)
    used = np.zeros(m, dtype=bool)
    for flat in np.argsort(np.where(allowed, cost, np.inf), axis=None):
        i, j = divmod(int(flat), m)
        if not allowed[i, j]:
            break
        if chosen[i] >= 0 or used[j]:
            continue
        chosen[i], best_cost[i], used[j] = j, cost[i, j], True
    # The radius drawn for an observation is that of the landmark it matched, or its nearest one.
    nearest = np.argmin(euclid, axis=1)
    return tuple(
        Association(int(indices[chosen[i]]) if chosen[i] >= 0 else -1, float(best_cost[i]),
                    float(radii[chosen[i]] if chosen[i] >= 0 else radii[nearest[i]]))
        for i in range(k)
    )
