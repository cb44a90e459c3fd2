"""Fusing duplicate landmarks: marginalising one out, the fusion update, and which pairs are duplicates."""

from __future__ import annotations

import numpy as np
import pytest

from core import ekf
from core.landmark_merge import duplicates, seen_together


def correlated_state(seed: int = 3) -> ekf.EkfState:
    rng = np.random.default_rng(seed)
    x = np.array([0.0, 0.0, 0.1, 2.0, 1.0, 2.1, 1.05, -1.0, 3.0])
    A = rng.normal(size=(9, 9)) * 0.05
    return ekf.EkfState(x, A @ A.T + np.eye(9) * 1e-3)


def test_removing_a_landmark_marginalises_it() -> None:
    state = correlated_state()
    out = ekf.remove_landmark(state, 1)
    keep = [0, 1, 2, 3, 4, 7, 8]
    assert out.x == pytest.approx(state.x[keep])
    assert pytest.approx(state.P[np.ix_(keep, keep)]) == out.P


def test_fusing_two_landmarks_is_the_update_that_they_coincide() -> None:
    state = correlated_state()
    out = ekf.merge_landmarks(state, 0, 1)
    assert out.x.size == state.x.size - 2
    a, b = state.x[3:5], state.x[5:7]
    P_aa, P_bb, P_ab = state.P[3:5, 3:5], state.P[5:7, 5:7], state.P[3:5, 5:7]
    # The fused point is the minimum-variance combination of the two estimates (their correlation included).
    C = P_aa + P_bb - P_ab - P_ab.T
    expected = a + (P_aa - P_ab) @ np.linalg.solve(C, b - a)
    assert out.x[3:5] == pytest.approx(expected, abs=1e-6)
    assert np.all(np.linalg.eigvalsh(out.P[3:5, 3:5]) <= np.linalg.eigvalsh(P_aa) + 1e-9)  # never less sure
    assert out.x[2] != pytest.approx(state.x[2], abs=1e-6)  # the correlated pose moved along


def test_duplicates_are_close_in_mahalanobis_terms_and_never_seen_together() -> None:
    state = correlated_state()
    ids, sightings = [0, 1, 2], [5, 9, 5]
    points = np.array([0, 1, 2])
    assert duplicates(state, points, ids, sightings, set(), 9.21) == (1, 0)  # keep the one seen more often
    assert duplicates(state, points, ids, sightings, seen_together([0, 1]), 9.21) is None
    assert duplicates(state, points[:1], ids, sightings, set(), 9.21) is None
    assert seen_together([3, 1, 3, 2]) == {(1, 2), (1, 3), (2, 3)}
