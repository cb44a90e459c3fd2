"""Seed 000's radius gate r = k*dX + m*dTheta + l with its cap, and the assignment."""

from __future__ import annotations

import numpy as np
import pytest

from core import ekf
from core.association import associate, gate_radius
from core.params import AssociationParams, EkfParams


def test_radius_formula_and_cap() -> None:
    p = AssociationParams(k=0.1, m=0.02, l=0.05, cap_m=0.3)
    assert gate_radius(0.0, 0.0, p) == pytest.approx(0.05)
    assert gate_radius(1.0, 0.0, p) == pytest.approx(0.15)
    assert gate_radius(0.0, 5.0, p) == pytest.approx(0.15)  # dTheta in degrees: 0.02 m per degree
    assert gate_radius(1.0, 5.0, p) == pytest.approx(0.25)
    assert gate_radius(10.0, 90.0, p) == pytest.approx(0.3)  # capped
    np.testing.assert_allclose(gate_radius(np.array([0.0, 3.0]), np.array([0.0, 0.0]), p), [0.05, 0.3])


def two_landmarks(variance: float = 1e-4) -> ekf.EkfState:
    x = np.array([0.0, 0.0, 0.0, 2.0, 0.0, 2.0, 0.5])
    return ekf.EkfState(x, np.eye(7) * variance)


def obs_for(points: np.ndarray):
    r = np.hypot(points[:, 0], points[:, 1])
    return points, r, np.arctan2(points[:, 1], points[:, 0])


def test_nearest_within_radius_each_landmark_once() -> None:
    state = two_landmarks()
    points = np.array([[2.04, 0.0], [2.02, 0.02], [2.0, 0.46], [3.0, 3.0]])
    xy, r, b = obs_for(points)
    out = associate(state, xy, r, b, np.zeros(2), np.zeros(2), AssociationParams(), EkfParams())
    assert [a.landmark for a in out] == [-1, 0, 1, -1]  # the closer of two claims wins landmark 0


def test_gate_grows_with_travel_since_last_seen() -> None:
    state = two_landmarks()
    xy, r, b = obs_for(np.array([[2.2, 0.0]]))
    near = associate(state, xy, r, b, np.zeros(2), np.zeros(2), AssociationParams(), EkfParams())
    far = associate(state, xy, r, b, np.array([2.0, 2.0]), np.zeros(2), AssociationParams(), EkfParams())
    assert near[0].landmark == -1
    assert far[0].landmark == 0
    assert far[0].radius_m == pytest.approx(0.25)


def test_mahalanobis_gate_uses_the_covariance() -> None:
    state = two_landmarks(1e-6)
    xy, r, b = obs_for(np.array([[2.03, 0.0]]))
    tight = associate(state, xy, r, b, np.zeros(2), np.zeros(2),
                      AssociationParams(gate="mahalanobis", mahalanobis_chi2=9.21), EkfParams(sigma_range_m=0.001,
                                                                                               sigma_range_per_m2=0.0))
    loose = associate(state, xy, r, b, np.zeros(2), np.zeros(2),
                      AssociationParams(gate="mahalanobis", mahalanobis_chi2=9.21), EkfParams(sigma_range_m=0.05))
    assert tight[0].landmark == -1
    assert loose[0].landmark == 0
