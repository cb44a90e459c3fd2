"""Joint compatibility branch and bound (Neira and Tardos, IEEE T-RA 2001) for range/bearing sightings.

Nearest neighbour decides each sighting alone. When the pose is uncertain,
the errors of simultaneous sightings are correlated (they share the pose),
and a set of pairings that each pass their own gate may still be
impossible together. JCBB searches the pairings of one batch for the
hypothesis with the most pairings whose *joint* innovation passes the
chi-square gate of its dimension, breaking ties by the lower joint NIS.

One refinement for sparse, similar-looking landmarks: every compatible
hypothesis with at most one pairing fewer than the most is *plausible*,
and a sighting that a plausible hypothesis pairs with another landmark is
ambiguous and left unpaired. One more pairing that happens to fit is no
evidence when the sighting may come from an unmapped neighbour.

Each sighting carries its own measurement covariance, so sightings carried
forward from earlier frames (with the odometry's noise since) can join the
search. Pure functions of the filter state; the costs are returned as data.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from core import ekf
from core.params import EkfParams

Array = NDArray[np.float64]
UNPAIRED = -1
MAX_NODES = 5000  # joint tests per batch before JCBB gives up and pairs nothing
MAX_CANDIDATES = 3  # the nearest landmarks (individual d2) a sighting may pair with


@dataclass(frozen=True, slots=True)
class Sightings:
    """Range/bearing sightings from the current pose, each with its (2, 2) measurement covariance."""

    ranges_m: Array
    bearings_rad: Array
    noise: Array  # (k, 2, 2)

    @staticmethod
    def measured(ranges_m: Array, bearings_rad: Array, params: EkfParams) -> Sightings:
        """Sightings with the filter's own measurement noise (`ekf.measurement_noise`)."""
        ranges_m, bearings_rad = np.asarray(ranges_m, dtype=float), np.asarray(bearings_rad, dtype=float)
        noise = np.array([ekf.measurement_noise(float(r), params) for r in ranges_m]).reshape(-1, 2, 2)
        return Sightings(ranges_m, bearings_rad, noise)

    def __len__(self) -> int:
        return int(self.ranges_m.size)

    def subset(self, rows: list[int]) -> Sightings:
        return Sightings(self.ranges_m[rows], self.bearings_rad[rows], self.noise[rows])


@dataclass(frozen=True, slots=True)
class Costs:
    """Individual squared Mahalanobis distances d2[i, j] of sighting i to landmark indices[j]."""

    d2: Array  # (k, m)
    indices: NDArray[np.int64]  # (m,) state landmark indices

    def novelty(self) -> Array:
        """Per sighting, the smallest d2 to any landmark (inf when the map is empty)."""
        return self.d2.min(axis=1) if self.d2.shape[1] else np.full(self.d2.shape[0], np.inf)


@dataclass(frozen=True, slots=True)
class JointResult:
    """Per sighting the state landmark index it pairs with, or -1; the joint NIS and its dimension."""

    pairs: tuple[int, ...]
    nis: float
    dof: int
    ambiguous: tuple[bool, ...]


def individual_costs(state: ekf.EkfState, sightings: Sightings, params: EkfParams,
                     indices: NDArray[np.int64] | None = None) -> Costs:
    """d2 of every (sighting, landmark) pair, each with its full innovation covariance."""
    idx = np.arange(state.landmark_count) if indices is None else np.asarray(indices, dtype=np.int64)
    d2 = np.full((len(sightings), idx.size), np.inf)
    if idx.size == 0:
        return Costs(d2, idx)
    for i, (r, b) in enumerate(zip(sightings.ranges_m, sightings.bearings_rad, strict=True)):
        residual, S = ekf.innovation_covariances(state, float(r), float(b), params)
        residual = residual[idx]
        S = S[idx] - ekf.measurement_noise(float(r), params) + sightings.noise[i]
        d2[i] = np.einsum("mi,mi->m", residual, np.linalg.solve(S, residual[..., None])[..., 0])
    return Costs(d2, idx)


def joint_nis(state: ekf.EkfState, sightings: Sightings, pairs: dict[int, int]) -> float:
    """Squared Mahalanobis distance of the stacked innovation of `pairs` {sighting: state landmark}."""
    return _Joint(state, sightings).nis(pairs)


class _Joint:
    """Joint NIS of hypotheses over one batch, each pairing's innovation and Jacobian blocks computed once."""

    def __init__(self, state: ekf.EkfState, sightings: Sightings) -> None:
        self.state, self.sightings = state, sightings
        self.blocks: dict[tuple[int, int], tuple[Array, Array, Array]] = {}

    def block(self, i: int, j: int) -> tuple[Array, Array, Array]:
        """Innovation (2,), d h / d pose (2, 3) and d h / d landmark (2, 2) of sighting i as landmark j."""
        if (i, j) not in self.blocks:
            pose = self.state.x[:3]
            landmark = self.state.x[3 + 2 * j: 5 + 2 * j]
            H_pose, H_landmark = ekf.observation_jacobians(pose, landmark)
            residual = np.array([self.sightings.ranges_m[i], self.sightings.bearings_rad[i]]) - ekf.observe(
                pose, landmark)
            residual[1] = (residual[1] + math.pi) % (2 * math.pi) - math.pi
            self.blocks[(i, j)] = (residual, H_pose, H_landmark)
        return self.blocks[(i, j)]

    def nis(self, pairs: dict[int, int]) -> float:
        if not pairs:
            return 0.0
        rows = sorted(pairs)
        n = len(rows)
        cols = np.concatenate([np.arange(3)] + [3 + 2 * pairs[i] + np.arange(2) for i in rows])
        H = np.zeros((2 * n, 3 + 2 * n))
        residual = np.zeros(2 * n)
        R = np.zeros((2 * n, 2 * n))
        for k, i in enumerate(rows):
            nu, H_pose, H_landmark = self.block(i, pairs[i])
            H[2 * k: 2 * k + 2, :3] = H_pose
            H[2 * k: 2 * k + 2, 3 + 2 * k: 5 + 2 * k] = H_landmark
            residual[2 * k: 2 * k + 2] = nu
            R[2 * k: 2 * k + 2, 2 * k: 2 * k + 2] = self.sightings.noise[i]
        S = H @ self.state.P[np.ix_(cols, cols)] @ H.T + R
        return float(residual @ np.linalg.solve(S, residual))


@functools.lru_cache(maxsize=256)
def joint_gate(pairings: int, confidence: float) -> float:
    """The chi-square bound of a hypothesis with `pairings` 2-dof pairings (cached: a search asks it often)."""
    return float(chi2.ppf(confidence, 2 * pairings)) if pairings else 0.0


def jcbb(state: ekf.EkfState, sightings: Sightings, costs: Costs, gate_chi2: float) -> JointResult:
    """The pairings of the best jointly compatible hypothesis that no plausible hypothesis contradicts.

    Candidates for a sighting are the landmarks within its individual gate
    `gate_chi2`; a hypothesis of n pairings is jointly compatible when its
    joint NIS is within the chi-square bound of 2n dof at the gate's own
    confidence. The best is the largest with the lowest joint NIS. A
    sighting tries its `MAX_CANDIDATES` nearest landmarks; past `MAX_NODES`
    joint tests nothing is paired.
    """
    k = len(sightings)
    confidence = float(chi2.cdf(gate_chi2, 2))
    candidates = [[int(costs.indices[j]) for j in np.argsort(costs.d2[i])[:MAX_CANDIDATES]
                   if costs.d2[i, j] <= gate_chi2] for i in range(k)]
    found = _search(_Joint(state, sightings), candidates, confidence)
    if found is None:
        return JointResult((UNPAIRED,) * k, 0.0, 0, tuple(bool(c) for c in candidates))
    most = max((len(h) for h, _ in found), default=0)
    plausible = [(h, nis) for h, nis in found if len(h) >= max(most - 1, 1)]
    best = min(((h, nis) for h, nis in plausible if len(h) == most), key=lambda hn: hn[1], default=({}, 0.0))[0]
    pairs, ambiguous = [], []
    for i in range(k):
        rivals = {h[i] for h, _ in plausible if i in h}
        agreed = best.get(i, UNPAIRED) if len(rivals) <= 1 else UNPAIRED
        pairs.append(agreed)
        ambiguous.append(agreed == UNPAIRED and bool(candidates[i]))
    kept = {i: j for i, j in enumerate(pairs) if j >= 0}
    return JointResult(tuple(pairs), joint_nis(state, sightings, kept), 2 * len(kept), tuple(ambiguous))


def _search(joint: _Joint, candidates: list[list[int]],
            confidence: float) -> list[tuple[dict[int, int], float]] | None:
    """Every compatible hypothesis with at least the most pairings found so far minus one (None past the budget)."""
    k = len(candidates)
    found: list[tuple[dict[int, int], float]] = []
    most, nodes = 0, 0

    def visit(i: int, chosen: dict[int, int], nis: float) -> bool:
        nonlocal most, nodes
        if i == k:
            if chosen and len(chosen) >= most - 1:
                found.append((dict(chosen), nis))
                most = max(most, len(chosen))
            return True
        used = set(chosen.values())
        for lm in candidates[i]:
            if lm in used:
                continue
            nodes += 1
            if nodes > MAX_NODES:
                return False
            trial = {**chosen, i: lm}
            trial_nis = joint.nis(trial)
            if trial_nis <= joint_gate(len(trial), confidence) and not visit(i + 1, trial, trial_nis):
                return False
        if len(chosen) + sum(1 for c in candidates[i + 1:] if c) >= most - 1:
            return visit(i + 1, chosen, nis)
        return True

    return found if visit(0, {}, 0.0) else None
