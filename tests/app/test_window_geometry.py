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


def test_depth_palette_is_near_red_far_blue_and_stable() -> None:
    from app.window.depth_view import BAD_INDEX, BAD_RGBA, HUMAN_INDEX, HUMAN_RGBA, palette

    first, second = palette(True, True), palette(True, True)
    assert np.array_equal(first, second)  # building it twice must not flip a shared colour map
    near, far = first[0], first[HUMAN_INDEX - 1]
    assert near[0] > near[2] and far[2] > far[0]
    assert tuple(first[HUMAN_INDEX]) == HUMAN_RGBA and tuple(first[BAD_INDEX]) == BAD_RGBA
    hidden = palette(False, False)
    assert tuple(hidden[HUMAN_INDEX])[:3] == (0, 0, 0)


def test_slice_line_breaks_at_depth_jumps_and_gaps() -> None:
    from app.window.slice_plot import surface_links

    x = np.array([1.0, 1.01, 1.02, 3.0, 3.01, np.nan, 3.02])
    y = np.zeros_like(x)
    assert list(surface_links(x, y)) == [True, True, False, True, False, False, False]


def test_vectorised_landmark_ellipses_match_the_single_ellipse() -> None:
    lms = [Landmark(1, 1.0, 2.0, 0.04, 0.01, 0.02, 5), Landmark(2, -1.0, 0.5, 0.01, -0.004, 0.03, 9),
           Landmark(3, 0.0, 0.0, float("nan"), 0.0, 0.01, 2)]
    x, y = geometry.landmark_ellipses(lms)
    shapes = np.split(x + 1j * y, np.flatnonzero(np.isnan(x)) + 1)
    drawn = [s[:-1] for s in shapes if len(s) > 1]
    assert len(drawn) == 2  # the NaN covariance draws nothing
    for lm, outline in zip(lms[:2], drawn, strict=True):
        single = geometry.ellipse(lm.x_m, lm.y_m, np.array([[lm.cov_xx, lm.cov_xy], [lm.cov_xy, lm.cov_yy]]))
        assert single is not None
        # The same curve (the start angle may differ by half a turn): compare the sets of points.
        distance = np.abs(outline[:, None] - single[None, :]).min(axis=1)
        assert distance.max() < 1e-9


def test_depth_indices_from_millimetres_match_the_metric_path() -> None:
    from app.window.depth_view import BAD_INDEX, DEPTH_RANGE_M, HUMAN_INDEX, indexed
    from core.depth import Blanked

    rng = np.random.default_rng(3)
    mm = rng.integers(0, 6000, (48, 64)).astype(np.uint16)
    human, bad = rng.random((48, 64)) < 0.1, mm < 400
    blanked = Blanked(0.0, mm, human, bad)
    lo, hi = DEPTH_RANGE_M
    scaled = (blanked.depth_m[::2, ::2] - np.float32(lo)) * np.float32((HUMAN_INDEX - 1) / (hi - lo))
    expected = np.clip(np.nan_to_num(scaled, nan=0.0), 0, HUMAN_INDEX - 1).astype(np.uint8)
    expected[human[::2, ::2]] = HUMAN_INDEX
    expected[bad[::2, ::2]] = BAD_INDEX
    assert np.array_equal(indexed(blanked), expected)
