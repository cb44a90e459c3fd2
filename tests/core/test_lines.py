"""RANSAC lines on noisy synthetic slices, and the line observation model's Jacobians."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from core.depth import SlicePoints
from core.lines import extract_lines, extract_scan_lines, line_to_world, normalise, observe_line, scan_line_points
from core.params import LineParams
from core.records import Scan, frozen_array

sys.path.insert(0, str(Path(__file__).parent))
from finite_differences import numeric_jacobian  # noqa: E402

N = 640
BEARINGS = np.linspace(math.radians(28.5), -math.radians(28.5), N)


def wall_slice(rho: float, alpha: float, rng: np.random.Generator, noise_mm_per_m2: float = 1.4) -> SlicePoints:
    """Rays hitting the line x cos(alpha) + y sin(alpha) = rho, with Kinect-like depth noise (z^2)."""
    d = np.stack([np.cos(BEARINGS), np.sin(BEARINGS)])
    denom = d[0] * math.cos(alpha) + d[1] * math.sin(alpha)
    t = np.where(denom > 1e-3, rho / np.maximum(denom, 1e-3), np.nan)
    x, y = t * d[0], t * d[1]
    x = x + rng.normal(0, 1, N) * noise_mm_per_m2 * 1e-3 * x**2  # depth noise is along the optical axis
    x[(t > 4.0) | (t < 0.8)] = np.nan
    return SlicePoints(0.0, 240, x, y * (x / (t * d[0])), np.zeros(N, bool), np.zeros(N, bool))


@pytest.mark.parametrize(("rho", "alpha_deg"), [(2.0, 0.0), (1.5, 20.0), (2.5, -35.0), (1.2, 60.0)])
def test_ransac_recovers_a_noisy_wall(rho: float, alpha_deg: float) -> None:
    rng = np.random.default_rng(4)
    found = extract_lines(wall_slice(rho, math.radians(alpha_deg), rng), LineParams(), rng).features
    assert len(found) == 1
    f = found[0]
    assert abs(math.degrees(f.alpha_rad) - alpha_deg) < 1.0
    assert abs(f.rho_m - rho) < 0.01


def test_ransac_finds_a_corner_as_two_lines() -> None:
    rng = np.random.default_rng(5)
    a = wall_slice(2.0, math.radians(40.0), rng)
    b = wall_slice(2.0, math.radians(-50.0), rng)
    ra, rb = np.hypot(a.x_m, a.y_m), np.hypot(b.x_m, b.y_m)
    take_a = np.nan_to_num(ra, nan=np.inf) <= np.nan_to_num(rb, nan=np.inf)
    x = np.where(take_a, a.x_m, b.x_m)
    y = np.where(take_a, a.y_m, b.y_m)
    found = extract_lines(SlicePoints(0.0, 240, x, y, a.human, a.bad), LineParams(), rng).features
    angles = sorted(round(math.degrees(f.alpha_rad)) for f in found)
    assert len(found) == 2 and abs(angles[0] + 50) <= 1 and abs(angles[1] - 40) <= 1


def test_no_line_in_scattered_points() -> None:
    rng = np.random.default_rng(6)
    x = rng.uniform(1, 4, N)
    y = rng.uniform(-2, 2, N)
    assert extract_lines(SlicePoints(0.0, 240, x, y, np.zeros(N, bool), np.zeros(N, bool)), LineParams(),
                         rng).features == ()


@pytest.mark.parametrize("pose", [np.array([0.3, -0.2, 0.4]), np.array([-1.0, 2.0, -2.5]), np.array([3.0, 0.5, 3.0])])
def test_line_observation_jacobians(pose: np.ndarray) -> None:
    for line in (np.array([2.0, 0.3]), np.array([-1.5, 2.0]), np.array([0.5, -1.2])):
        z, H_pose, H_line = observe_line(pose, line)
        np.testing.assert_allclose(H_pose, numeric_jacobian(lambda p, line=line: observe_line(p, line)[0], pose),
                                   atol=1e-6)
        np.testing.assert_allclose(H_line, numeric_jacobian(lambda l_: observe_line(pose, l_)[0], line), atol=1e-6)
        assert z[0] >= 0


def test_line_to_world_jacobians_and_inverse() -> None:
    pose = np.array([0.7, -0.4, 1.1])
    world, G_pose, G_z = line_to_world(pose, 1.8, -0.3)
    np.testing.assert_allclose(G_pose, numeric_jacobian(lambda p: line_to_world(p, 1.8, -0.3)[0], pose), atol=1e-6)
    np.testing.assert_allclose(
        G_z, numeric_jacobian(lambda z: line_to_world(pose, z[0], z[1])[0], np.array([1.8, -0.3])), atol=1e-6)
    z, _, _ = observe_line(pose, world)
    np.testing.assert_allclose(z, [1.8, -0.3], atol=1e-12)
    assert normalise(-1.0, 0.0) == pytest.approx((1.0, -math.pi))


def test_a_line_does_not_bridge_a_gap_between_two_collinear_walls() -> None:
    """Two stretches of one wall 1 m apart (a doorway): the fitted extent stays on one stretch."""
    rng = np.random.default_rng(8)
    s = wall_slice(2.0, 0.0, rng)
    x, y = s.x_m.copy(), s.y_m.copy()
    doorway = (y > -0.4) & (y < 0.6)
    x[doorway] = np.nan
    found = extract_lines(SlicePoints(0.0, 240, x, y, s.human, s.bad), LineParams(min_points=20), rng).features
    assert found
    for f in found:
        ys = sorted((f.y0_m, f.y1_m))
        assert not (ys[0] < -0.4 and ys[1] > 0.6), (f.y0_m, f.y1_m)


def _box_scan(back_m: float = 1.5, side_m: float = 1.0, blind: tuple[float, float] = (0.3, 0.9)) -> Scan:
    """A merged-like scan (1024 bins) in a corridor: walls at y = +-side_m and x = -back_m, NaN in a blind band."""
    angles = (np.arange(1024) - 512) * (2 * math.pi / 1024)
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        to_side = np.where(np.abs(s) > 1e-9, side_m / np.abs(s), np.inf)
        to_back = np.where(c < -1e-9, back_m / -c, np.inf)
    r = np.minimum(to_side, to_back)
    r[(np.abs(angles) > blind[0]) & (np.abs(angles) < blind[1])] = np.nan  # the blind spot between the sensors
    r[np.abs(angles) <= blind[0]] = np.inf  # nothing ahead within range
    return Scan(0.0, frozen_array(angles), frozen_array(r), 0.02, 5.6)


def test_scan_points_start_after_the_blind_spot_so_the_wall_behind_is_one_run() -> None:
    points = scan_line_points(_box_scan())
    x = np.asarray(points.x_m)
    # the back wall (x = -1.5) is crossed by the scan's +-pi seam; in the new order its points are consecutive
    back = np.flatnonzero(np.isfinite(x) & (np.abs(x + 1.5) < 1e-6))
    assert back.size > 100 and np.all(np.diff(back) == 1)


def test_lines_of_a_merged_scan_include_the_walls_behind_the_robot() -> None:
    lines = extract_scan_lines(_box_scan(), LineParams(), np.random.default_rng(1))
    found = {(round(f.rho_m, 2), round(math.degrees(f.alpha_rad)) % 360) for f in lines.features}
    assert (1.5, 180) in found  # the wall behind, across the seam
    assert (1.0, 90) in found and (1.0, 270) in found  # both side walls
