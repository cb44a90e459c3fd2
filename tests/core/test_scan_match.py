"""The Gauss-Newton scan matcher: interpolation, Jacobians, recovery of a known offset, degeneracy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core import grid
from core.params import GridParams
from core.records import Pose2D, Scan, frozen_array
from core.scan_match import (
    MatchOptions,
    PosePrior,
    ProbabilityMap,
    interpolate,
    match,
    residuals_and_jacobian,
    scan_points,
)


def room_scan(pose: Pose2D, beams: int = 360, fov_rad: float = 2 * math.pi, half_w: float = 3.013,
              half_h: float = 2.021, pillar: tuple[float, float] | None = (1.007, 0.813)) -> Scan:
    """Ray cast a rectangular room (and a square pillar) from a pose: a synthetic laser scan.

    The walls sit off the cell boundaries, as real walls do; on a boundary every wall reads half a cell off
    the same way, a discretisation bias no matcher can see.
    """
    angles = np.linspace(-fov_rad / 2, fov_rad / 2, beams, endpoint=fov_rad < 2 * math.pi)
    ranges = np.full(beams, np.inf)
    segments = [((-half_w, -half_h), (half_w, -half_h)), ((half_w, -half_h), (half_w, half_h)),
                ((half_w, half_h), (-half_w, half_h)), ((-half_w, half_h), (-half_w, -half_h))]
    if pillar is not None:
        px, py = pillar
        s = 0.15
        corners = [(px - s, py - s), (px + s, py - s), (px + s, py + s), (px - s, py + s)]
        segments += [(corners[k], corners[(k + 1) % 4]) for k in range(4)]
    o = np.array([pose.x_m, pose.y_m])
    for k, a in enumerate(angles):
        d = np.array([math.cos(a + pose.yaw_rad), math.sin(a + pose.yaw_rad)])
        for p, q in segments:
            p, q = np.array(p), np.array(q)
            e = q - p
            den = d[0] * (-e[1]) + d[1] * e[0]
            if abs(den) < 1e-12:
                continue
            w = p - o
            t = (w[0] * (-e[1]) + w[1] * e[0]) / den
            u = (d[0] * w[1] - d[1] * w[0]) / den
            if t > 0 and 0 <= u <= 1:
                ranges[k] = min(ranges[k], t)
    return Scan(0.0, frozen_array(angles), frozen_array(ranges), 0.02, 10.0)


def built_map(pose: Pose2D, resolution_m: float, scans: int = 1) -> ProbabilityMap:
    params = GridParams(resolution_m=resolution_m, size_m=10.0, beam_step=1)
    g = grid.empty_grid(params)
    for _ in range(scans):
        g = grid.integrate(g, room_scan(pose), pose, params)
    return ProbabilityMap.of(g)


def test_interpolation_gradient_matches_finite_differences() -> None:
    pmap = built_map(Pose2D(0.0, 0.0, 0.0), 0.05)
    rng = np.random.default_rng(3)
    xy = rng.uniform(-2.9, 2.9, (200, 2))
    _, grad = interpolate(pmap, xy)
    h = 1e-6
    for axis in (0, 1):
        step = np.zeros(2)
        step[axis] = h
        numeric = (interpolate(pmap, xy + step)[0] - interpolate(pmap, xy - step)[0]) / (2 * h)
        # Bilinear interpolation is smooth inside a cell; skip points within h of a cell boundary.
        u = (xy[:, axis] - (pmap.origin_x_m if axis == 0 else pmap.origin_y_m)) / pmap.resolution_m - 0.5
        inside = np.abs(u - np.round(u)) > 1e-3
        np.testing.assert_allclose(grad[inside, axis], numeric[inside], rtol=1e-4, atol=1e-6)


def test_residual_jacobian_matches_finite_differences() -> None:
    pmap = built_map(Pose2D(0.0, 0.0, 0.0), 0.05)
    points = scan_points(room_scan(Pose2D(0.03, -0.02, 0.04)))
    xi = np.array([0.01, 0.02, 0.03])
    _, jac = residuals_and_jacobian(pmap, points, xi)
    h = 1e-7
    for k in range(3):
        d = np.zeros(3)
        d[k] = h
        numeric = (residuals_and_jacobian(pmap, points, xi + d)[0]
                   - residuals_and_jacobian(pmap, points, xi - d)[0]) / (2 * h)
        close = np.isclose(jac[:, k], numeric, rtol=1e-3, atol=1e-4)
        assert close.mean() > 0.97  # a few points straddle a cell boundary within h


@pytest.mark.parametrize("offset", [(0.1, 0.0, math.radians(5)), (-0.1, 0.08, math.radians(-5))])
def test_matcher_recovers_a_known_offset(offset: tuple[float, float, float]) -> None:
    truth = Pose2D(0.2, -0.1, 0.1)
    levels = [built_map(Pose2D(0.0, 0.0, 0.0), r) for r in (0.2, 0.1, 0.05)]
    points = scan_points(room_scan(truth))
    guess = Pose2D(truth.x_m + offset[0], truth.y_m + offset[1], truth.yaw_rad + offset[2])
    result = match(levels, points, guess, MatchOptions(iterations=20))
    assert result.matched
    assert math.hypot(result.pose.x_m - truth.x_m, result.pose.y_m - truth.y_m) < 0.02
    assert abs(result.pose.yaw_rad - truth.yaw_rad) < math.radians(0.5)


def test_coarse_levels_widen_the_basin() -> None:
    truth = Pose2D(0.2, -0.1, 0.1)
    levels = [built_map(Pose2D(0.0, 0.0, 0.0), r) for r in (0.2, 0.1, 0.05)]
    points = scan_points(room_scan(truth))
    guess = Pose2D(truth.x_m + 0.35, truth.y_m - 0.17, truth.yaw_rad + 0.1)
    multi = match(levels, points, guess, MatchOptions(iterations=20))
    fine_only = match(levels[-1:], points, guess, MatchOptions(iterations=20))
    assert math.hypot(multi.pose.x_m - truth.x_m, multi.pose.y_m - truth.y_m) < 0.02
    assert math.hypot(fine_only.pose.x_m - truth.x_m, fine_only.pose.y_m - truth.y_m) > 0.1


def test_a_corridor_is_degenerate_and_the_prior_holds_it() -> None:
    # Two long parallel walls and nothing else: the scan fixes y and yaw, not x.
    params = GridParams(resolution_m=0.05, size_m=30.0, beam_step=1)
    origin = Pose2D(0.0, 0.0, 0.0)

    def corridor(pose: Pose2D) -> Scan:
        scan = room_scan(pose, fov_rad=math.radians(57), beams=160, half_w=100.0, half_h=1.013, pillar=None)
        far = np.where(np.asarray(scan.ranges_m) > 6.0, np.inf, scan.ranges_m)  # the end walls are out of range
        return Scan(0.0, scan.angles_rad, frozen_array(far), 0.02, 6.0)

    g = grid.empty_grid(params)
    for x in np.arange(-2.0, 2.01, 0.1):  # walls seen from many places read continuous, as in a built map
        g = grid.integrate(g, corridor(Pose2D(x, 0.0, 0.0)), Pose2D(x, 0.0, 0.0), params)
    pmap = ProbabilityMap.of(g)
    points = scan_points(corridor(Pose2D(0.0, 0.0, 0.0)))
    guess = Pose2D(0.3, 0.05, 0.0)
    free = match([pmap], points, guess, MatchOptions())
    assert free.degeneracy > 0.9
    held = match([pmap], points, guess, MatchOptions(), PosePrior(guess, np.diag([1e4, 1e4, 1e4])))
    assert abs(held.pose.x_m - 0.3) < 0.01  # along the corridor the prior decides
    assert abs(held.pose.y_m) < 0.02  # across it the scan does
    room = match([built_map(origin, 0.05)], scan_points(room_scan(Pose2D(0.05, 0.0, 0.0))),
                 Pose2D(0.05, 0.0, 0.0), MatchOptions())
    assert room.degeneracy < 0.6
