"""Duplicate landmarks found and fused (landmark logs, core/sighting_slam.py).

A landmark is mapped twice when the filter is briefly too sure of itself and
refuses a true sighting: the copy then steals its sightings and every later
sighting of either is ambiguous. Two point landmarks are taken for one when
their difference is within `association.merge_chi2` of zero (squared
Mahalanobis distance, with the full covariance of the difference) and they
were never seen in the same batch (a camera frame sees each object once).
The one seen more often is kept; the fusion is an EKF update (ekf.merge_landmarks).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from core import ekf


def pair_key(a: int, b: int) -> tuple[int, int]:
    return (a, b) if a < b else (b, a)


def seen_together(ids: Iterable[int]) -> set[tuple[int, int]]:
    """Every pair of landmark ids in one batch: they are different objects."""
    unique = sorted(set(ids))
    return {(a, b) for k, a in enumerate(unique) for b in unique[k + 1:]}


def duplicates(filt: ekf.EkfState, points: NDArray[np.int64], ids: list[int], sightings: list[int],
               distinct: set[tuple[int, int]], gate_chi2: float) -> tuple[int, int] | None:
    """The (keep, drop) state indices of the closest duplicate pair, or None.

    `ids` and `sightings` are per state index (landmark id, times seen). Pairs
    farther apart than the gate allows even at their combined sigmas are
    skipped before the covariance of their difference is formed.
    """
    if points.size < 2:
        return None
    cols = (3 + 2 * points[:, None] + np.arange(2)[None, :]).reshape(-1)
    xy = filt.x[cols].reshape(-1, 2)
    P = filt.P[np.ix_(cols, cols)].reshape(points.size, 2, points.size, 2).transpose(0, 2, 1, 3)
    diag = P[np.arange(points.size), np.arange(points.size)]  # (m, 2, 2)
    sigma = np.sqrt(np.trace(diag, axis1=1, axis2=2))
    d = xy[:, None, :] - xy[None, :, :]
    near = np.linalg.norm(d, axis=2) <= np.sqrt(gate_chi2) * (sigma[:, None] + sigma[None, :])
    rows, cols_ = np.nonzero(np.triu(near, k=1))
    best: tuple[int, int] | None = None
    best_d2 = gate_chi2
    for a, b in zip(rows.tolist(), cols_.tolist(), strict=True):
        if pair_key(ids[points[a]], ids[points[b]]) in distinct:
            continue
        C = diag[a] + diag[b] - P[a, b] - P[b, a] + np.eye(2) * 1e-12
        d2 = float(d[a, b] @ np.linalg.solve(C, d[a, b]))
        if d2 <= best_d2:
            best, best_d2 = (int(points[a]), int(points[b])), d2
    if best is None:
        return None
    i, j = best
    return (i, j) if sightings[i] >= sightings[j] else (j, i)
