"""Drawing geometry: ellipse axes, ring caps, NaN-separated shapes."""

from __future__ import annotations

import math

import numpy as np

from app.window import geometry
from core.records import Landmark, Pose2D


def test_two_sigma_ellipse_of_a_rotated_covariance() -> None:
    angle = math.radians(30)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    cov = rot @ np.diag([0.04, 0.01]) @ rot.T  # sigmas 0.2 and 0.1 m
    outline = geometry.ellipse(1.0, 2.0, cov, deviations=2.0)
    assert outline is not None
    offsets = outline - complex(1.0, 2.0)
    radii = np.abs(offsets)
    assert math.isclose(radii.max(), 0.4, rel_tol=1e-3) and math.isclose(radii.min(), 0.2, rel_tol=1e-2)
    major = offsets[np.argmax(radii)]
    assert math.isclose(abs(math.remainder(np.angle(major) - angle, math.pi)), 0.0, abs_tol=0.02)


def test_non_finite_covariance_draws_nothing() -> None:
    assert geometry.ellipse(0.0, 0.0, np.array([[np.nan, 0.0], [0.0, 1.0]])) is None


def test_rings_grow_with_sightings_and_are_capped() -> None:
    assert len(geometry.ring_radii(1)) == 1
    assert len(geometry.ring_radii(15, per_ring=5)) == 3
    assert len(geometry.ring_radii(10_000, per_ring=5, cap=6)) == 6
    assert np.all(np.diff(geometry.ring_radii(30)) > 0)


def test_shapes_are_separated_by_nan() -> None:
    lms = [Landmark(0, 0.0, 0.0, 0.01, 0.0, 0.01, 12), Landmark(1, 2.0, 0.0, 0.01, 0.0, 0.01, 1)]
    x, y = geometry.landmark_rings(lms, per_ring=5)
    assert np.isnan(x).sum() == 3  # 2 rings + 1 ring, each closed by a NaN
    x, y = geometry.pair_lines(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))
    assert list(x[:2]) == [0.0, 1.0] and np.isnan(x[2])
    x, y = geometry.robot_marker(Pose2D(1.0, 1.0, math.pi / 2), length_m=0.3)
    assert math.isclose(y[np.isfinite(y)].max(), 1.3)
