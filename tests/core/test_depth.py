"""Blanking masks, the SDK layout, the slice and the band pseudo-scan."""

from __future__ import annotations

import numpy as np

from core.depth import band_scan, blank, slice_row
from core.params import DepthParams
from core.records import DepthFrame, Intrinsics

K = Intrinsics.from_fov(640, 480, 57.0, 43.0)


def sdk_frame(depth_mm: np.ndarray, player: np.ndarray) -> DepthFrame:
    return DepthFrame.from_sdk(1.5, (depth_mm.astype(np.uint16) << 3) | player.astype(np.uint16))


def test_sdk_layout_round_trip() -> None:
    depth = np.full((480, 640), 2000, dtype=np.uint16)
    player = np.zeros((480, 640), dtype=np.uint8)
    player[100:200, 300:350] = 3
    frame = sdk_frame(depth, player)
    assert frame.depth_mm[0, 0] == 2000 and frame.player_index[150, 320] == 3
    np.testing.assert_array_equal(frame.to_sdk() >> 3, depth)
    assert not frame.depth_mm.flags.writeable


def test_masks_mark_humans_and_bad_data_without_deleting() -> None:
    depth = np.full((480, 640), 2000, dtype=np.uint16)
    depth[:, :10] = 0  # glass / no reading
    player = np.zeros((480, 640), dtype=np.uint8)
    player[:, 300:320] = 1
    b = blank(sdk_frame(depth, player))
    assert b.bad[:, :10].all() and not b.bad[:, 10:].any()
    assert b.human[:, 300:320].all() and b.human.sum() == 480 * 20
    assert np.isnan(b.depth_m[:, :10]).all() and np.isnan(b.depth_m[:, 300:320]).all()
    assert b.depth_m[0, 100] == np.float32(2.0)
    assert b.bad.shape == (480, 640)  # the masks keep every pixel: marked, not removed


def test_no_player_index_means_no_humans() -> None:
    frame = DepthFrame(0.0, np.full((480, 640), 1000, dtype=np.uint16), None)
    assert not blank(frame).human.any()


def test_slice_is_robot_frame() -> None:
    depth = np.full((480, 640), 2000, dtype=np.uint16)
    s = slice_row(blank(sdk_frame(depth, np.zeros_like(depth, dtype=np.uint8))), K, DepthParams())
    assert s.row == 240
    np.testing.assert_allclose(s.x_m, 2.0, atol=1e-6)  # x forward = optical depth
    assert s.y_m[0] > 0 > s.y_m[-1]  # image left is robot left (+y)


def test_band_scan_takes_nearest_in_band_and_ignores_floor() -> None:
    z = np.full((480, 640), 3000, dtype=np.uint16)
    rows = np.arange(480)
    fy, cy, h = K.fy_px, K.cy_px, DepthParams().camera_height_m
    # The floor seen by the lower rows, closer than the wall: must not enter the band.
    down = (rows - cy) / fy
    floor = np.where(down > 0, h / np.maximum(down, 1e-9) * 1000, 0)
    z = np.where((down[:, None] > 0) & (floor[:, None] < 3000), floor[:, None], z).astype(np.uint16)
    z[200:230, 100:110] = 1500  # an obstacle at camera height
    scan = band_scan(blank(sdk_frame(z, np.zeros_like(z, dtype=np.uint8))), K, DepthParams())
    lateral = np.tan(scan.angles_rad)
    forward = scan.ranges_m / np.sqrt(1 + lateral**2)
    np.testing.assert_allclose(forward[100:110], 1.5, atol=1e-3)
    np.testing.assert_allclose(forward[300:310], 3.0, atol=1e-3)


def test_band_scan_no_return_is_inf_and_people_are_nan() -> None:
    z = np.zeros((480, 640), dtype=np.uint16)
    z[:, 300:310] = 2000
    player = np.zeros_like(z, dtype=np.uint8)
    player[:, 300:310] = 2
    scan = band_scan(blank(sdk_frame(z, player)), K, DepthParams())
    assert np.isposinf(scan.ranges_m[:300]).all() and np.isposinf(scan.ranges_m[310:]).all()
    assert np.isnan(scan.ranges_m[300:310]).all()


def quantised_wall_mm(distance_m: float, seed: int) -> np.ndarray:
    """A wall at `distance_m` as the Kinect reads it: disparity with 0.06 px noise, in 1/8-px steps."""
    fb_px_m = K.fx_px * 0.075  # focal length x the 7.5 cm baseline
    rng = np.random.default_rng(seed)
    disparity = fb_px_m / distance_m + rng.normal(0.0, 0.06, (480, 640))
    z_m = fb_px_m / (np.round(disparity * 8.0) / 8.0)
    return np.round(z_m * 1000.0).astype(np.uint16)


def test_band_scan_of_a_noisy_quantised_wall_is_not_short() -> None:
    depth = quantised_wall_mm(3.0, seed=5)
    blanked = blank(sdk_frame(depth, np.zeros_like(depth, dtype=np.uint8)))

    def forward_m(params: DepthParams) -> np.ndarray:
        scan = band_scan(blanked, K, params)
        return np.asarray(scan.ranges_m) / np.sqrt(1 + np.tan(scan.angles_rad) ** 2)

    nearest_only = forward_m(DepthParams(band_surface_mm_per_m2=0.0))
    surface = forward_m(DepthParams())
    assert np.median(nearest_only) < 3.0 - 0.015  # seed 001's nearest sample: the lowest disparity step
    assert abs(float(np.median(surface)) - 3.0) < 0.004
    assert np.std(surface) < 0.5 * np.std(nearest_only)


def test_band_scan_keeps_a_near_obstacle_in_front_of_a_close_wall() -> None:
    depth = quantised_wall_mm(2.0, seed=6)
    depth[200:204, 300:320] = 1850  # a thin edge 15 cm in front: beyond the surface spread at 2 m (32 mm)
    scan = band_scan(blank(sdk_frame(depth, np.zeros_like(depth, dtype=np.uint8))), K, DepthParams())
    forward = np.asarray(scan.ranges_m) / np.sqrt(1 + np.tan(scan.angles_rad) ** 2)
    np.testing.assert_allclose(forward[300:320], 1.85, atol=1e-3)
    assert abs(float(np.median(forward[:280])) - 2.0) < 0.004
