"""Seed 004's merged scan: nearest endpoint per bin, mounts, REP 117 versus the seed's 10 m blind spot."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from core.params import LaserParams
from core.records import Pose2D, Scan, frozen_array
from core.scan_merge import (
    SEED_BLIND_RANGE_M,
    SOURCE_KINECT,
    SOURCE_LASER,
    SOURCE_NONE,
    grid_angles,
    kinect_within,
    merge_scans,
    merge_with_params,
    with_kinect_beams,
    without_laser_edges,
)

URG_STEP = 2.0 * math.pi / 1024
CENTRED = Pose2D(0.0, 0.0, 0.0)


def scan(angles: list[float] | np.ndarray, ranges: list[float] | np.ndarray, lo: float = 0.02,
         hi: float = 5.6, stamp: float = 1.0) -> Scan:
    return Scan(stamp, frozen_array(np.asarray(angles, float)), frozen_array(np.asarray(ranges, float)), lo, hi)


def urg(ranges: np.ndarray | float) -> Scan:
    angles = np.arange(-384, 385) * URG_STEP
    return scan(angles, np.broadcast_to(np.asarray(ranges, float), angles.shape).copy())


def kinect(ranges: np.ndarray | float) -> Scan:
    angles = np.arctan((np.arange(640) - 319.5) / 571.0)
    return scan(angles, np.broadcast_to(np.asarray(ranges, float), angles.shape).copy(), 0.8, 4.0)


def bin_of(merged_angles: np.ndarray, angle: float) -> int:
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (merged_angles - angle))))))


def test_the_grid_follows_the_urg_1024_bins_and_every_laser_beam_has_its_own() -> None:
    merged = merge_scans(None, urg(2.0), laser_mount=CENTRED)
    assert len(merged.scan.ranges_m) == 1024
    assert np.count_nonzero(merged.source == SOURCE_LASER) == 769
    np.testing.assert_allclose(merged.scan.angles_rad, grid_angles(1024))
    assert not merged.scan.ranges_m.flags.writeable and not merged.source.flags.writeable


def test_nearest_endpoint_wins_across_beams_and_sensors() -> None:
    # Three Kinect beams inside one bin around 0.1 rad, and a laser beam there too.
    k = scan([0.1, 0.1 + 0.0005, 0.1 - 0.0005], [2.0, 1.5, 3.0], 0.8, 4.0)
    far_laser = scan([0.1], [2.5])
    near_laser = scan([0.1], [1.2])
    merged = merge_scans(k, far_laser, laser_mount=CENTRED)
    i = bin_of(merged.scan.angles_rad, 0.1)
    assert merged.scan.ranges_m[i] == pytest.approx(1.5)
    assert merged.source[i] == SOURCE_KINECT
    merged = merge_scans(k, near_laser, laser_mount=CENTRED)
    assert merged.scan.ranges_m[i] == pytest.approx(1.2)
    assert merged.source[i] == SOURCE_LASER


def test_mount_offsets_move_endpoints_into_the_robot_frame() -> None:
    mount = Pose2D(0.1, 0.2, math.pi / 2)  # laser left of centre, facing left
    merged = merge_scans(None, scan([0.0], [1.0]), laser_mount=mount)
    x, y = 0.1, 1.2  # one metre along the laser's x axis, which points along the robot's y
    i = bin_of(merged.scan.angles_rad, math.atan2(y, x))
    assert merged.scan.ranges_m[i] == pytest.approx(math.hypot(x, y))
    assert merged.source[i] == SOURCE_LASER
    assert abs(merged.scan.angles_rad[i] - math.atan2(y, x)) <= math.pi / 1024 + 1e-12
    # A Kinect 0.3 m ahead of the centre: a 1 m return straight ahead is 1.3 m from the robot's centre.
    merged = merge_scans(scan([0.0], [1.0], 0.8, 4.0), None, kinect_mount=Pose2D(0.3, 0.0, 0.0))
    assert merged.scan.ranges_m[bin_of(merged.scan.angles_rad, 0.0)] == pytest.approx(1.3)


def test_backward_laser_and_forward_kinect_leave_the_seeds_blind_spot() -> None:
    merged = merge_scans(kinect(2.0), urg(3.0))  # laser facing backwards (the default mount)
    a = np.abs(merged.scan.angles_rad)
    front, back = a < math.radians(27.0), a > math.radians(46.0)
    blind = (a > math.radians(30.0)) & (a < math.radians(44.0))
    assert np.all(merged.source[front] == SOURCE_KINECT) and np.all(merged.source[back] == SOURCE_LASER)
    assert np.all(merged.source[blind] == SOURCE_NONE)
    assert np.all(np.isnan(merged.scan.ranges_m[blind]))  # REP 117: unknown, not free
    useful = np.count_nonzero(merged.source != SOURCE_NONE) * 360.0 / len(a)
    assert useful == pytest.approx(58.5 + 270.0, abs=1.0)  # the seed: 57 + 270 = 327 degrees useful


def test_rep117_keeps_the_sensor_readings_and_seed_fills_ten_metres() -> None:
    ranges = np.full(769, 3.0)
    ranges[:100] = np.inf  # nothing within range
    ranges[100:150] = np.nan  # invalid
    laser = urg(ranges)
    rep = merge_scans(None, laser, laser_mount=CENTRED)
    assert np.count_nonzero(np.isposinf(rep.scan.ranges_m)) == 100
    assert np.count_nonzero(rep.source == SOURCE_LASER) == 769 - 150
    seed = merge_scans(None, laser, laser_mount=CENTRED, blind_fill="seed")
    assert np.all(np.isfinite(seed.scan.ranges_m))
    assert np.all(seed.scan.ranges_m[seed.source == SOURCE_NONE] == SEED_BLIND_RANGE_M)
    assert np.count_nonzero(seed.scan.ranges_m == SEED_BLIND_RANGE_M) == 1024 - (769 - 150)
    assert seed.scan.range_max_m < SEED_BLIND_RANGE_M  # filtered as beyond range, as in the seed


def test_an_endpoint_beats_another_sensors_no_return_and_too_near_beats_both() -> None:
    k = scan([0.0], [np.inf], 0.8, 4.0)
    merged = merge_scans(k, scan([0.0], [2.0]), laser_mount=CENTRED)
    assert merged.scan.ranges_m[bin_of(merged.scan.angles_rad, 0.0)] == 2.0
    merged = merge_scans(scan([0.0], [-np.inf], 0.8, 4.0), scan([0.0], [2.0]), laser_mount=CENTRED)
    assert merged.scan.ranges_m[bin_of(merged.scan.angles_rad, 0.0)] == -np.inf


def test_params_choose_mounts_grid_and_fill() -> None:
    params = LaserParams(mount_x_m=-0.1, mount_y_m=0.05, mount_yaw_rad=3.0, kinect_mount_x_m=0.12,
                         blind_fill="seed", bin_deg=1.0)
    k, laser = kinect(2.0), urg(3.0)
    got = merge_with_params(k, laser, params)
    want = merge_scans(k, laser, kinect_mount=Pose2D(0.12, 0.0, 0.0), laser_mount=Pose2D(-0.1, 0.05, 3.0),
                       bin_rad=math.radians(1.0), blind_fill="seed")
    assert len(got.scan.ranges_m) == 360
    np.testing.assert_array_equal(got.scan.ranges_m, want.scan.ranges_m)
    np.testing.assert_array_equal(got.source, want.source)


def test_stamp_limits_and_bad_input() -> None:
    merged = merge_scans(scan([0.0], [1.0], 0.8, 4.0, stamp=2.0), scan([0.0], [1.0], 0.02, 5.6, stamp=2.5))
    assert (merged.scan.stamp_s, merged.scan.range_min_m, merged.scan.range_max_m) == (2.5, 0.02, 5.6)
    assert np.all(np.isnan(merge_scans(None, None).scan.ranges_m))
    with pytest.raises(ValueError, match="blind_fill"):
        merge_scans(None, None, blind_fill="zero")
    with pytest.raises(ValueError, match="bin_rad"):
        merge_scans(None, None, bin_rad=0.0)


def test_merge_is_fast_enough_for_the_frame_rate() -> None:
    rng = np.random.default_rng(4)
    k, laser = kinect(rng.uniform(0.8, 4.0, 640)), urg(rng.uniform(0.05, 5.6, 769))
    times = []
    for _ in range(30):
        start = time.perf_counter()
        merge_scans(k, laser)
        times.append(time.perf_counter() - start)
    # The target is 1 ms (slamdesk bench reports merge_ms); 3 ms leaves room for a loaded test machine.
    assert float(np.median(times)) < 3e-3


def test_the_backends_scan_keeps_every_kinect_endpoint_of_the_bins_the_kinect_won() -> None:
    k = kinect(3.0)
    merged = merge_scans(k, urg(2.0))
    full = with_kinect_beams(merged, k)
    kinect_bins = int(np.count_nonzero(merged.source == SOURCE_KINECT))
    assert 100 < kinect_bins < 640  # about four Kinect columns to a bin
    assert int(np.count_nonzero(full.source == SOURCE_KINECT)) == 640
    assert int(np.count_nonzero(full.source == SOURCE_LASER)) == int(np.count_nonzero(merged.source == SOURCE_LASER))
    assert len(full.scan.ranges_m) == len(full.source) == len(merged.source) - kinect_bins + 640
    assert np.all(np.diff(full.scan.angles_rad) >= 0)
    on_kinect = full.source == SOURCE_KINECT
    np.testing.assert_allclose(np.sort(full.scan.angles_rad[on_kinect]), np.sort(k.angles_rad), atol=1e-12)
    np.testing.assert_allclose(full.scan.ranges_m[on_kinect], 3.0)
    assert with_kinect_beams(merged, None) is merged


def test_a_bin_the_laser_won_stays_the_lasers() -> None:
    k = scan([0.1, 0.1 + 0.0005], [2.0, 2.1], 0.8, 4.0)
    merged = merge_scans(k, scan([0.1], [1.0]), laser_mount=CENTRED)
    full = with_kinect_beams(merged, k)
    assert np.count_nonzero(full.source == SOURCE_KINECT) == 0
    assert full.scan.ranges_m[bin_of(full.scan.angles_rad, 0.1)] == pytest.approx(1.0)


def test_hector_does_not_match_the_lasers_beams_near_its_field_of_view_edges() -> None:
    merged = merge_scans(kinect(3.0), urg(2.0))  # the laser faces backwards: its edges at +-45 deg
    margin = math.radians(40.0)
    matched = without_laser_edges(merged, urg(2.0), Pose2D(0.0, 0.0, math.pi), margin)
    bearing = np.abs(merged.scan.angles_rad)
    laser = merged.source == SOURCE_LASER
    near = laser & (bearing < math.radians(85.0) - 1e-9)
    assert np.all(np.isnan(matched.ranges_m[near])) and np.count_nonzero(near) > 400 / 2
    assert np.all(np.isfinite(matched.ranges_m[laser & (bearing > math.radians(85.5))]))
    kinect_bins = merged.source == SOURCE_KINECT
    np.testing.assert_array_equal(matched.ranges_m[kinect_bins], merged.scan.ranges_m[kinect_bins])
    assert without_laser_edges(merged, urg(2.0), Pose2D(0.0, 0.0, math.pi), 0.0) is merged.scan


def test_a_laser_that_sees_all_around_has_no_edges() -> None:
    angles = np.arange(-180, 180) * math.radians(1.0)
    rplidar = scan(angles, np.full(360, 2.0), 0.15, 12.0)
    merged = merge_scans(None, rplidar, laser_mount=CENTRED, bin_rad=math.radians(1.0))
    assert without_laser_edges(merged, rplidar, CENTRED, math.radians(40.0)) is merged.scan


def test_the_kinects_far_returns_are_left_out_of_the_match_and_the_lasers_kept() -> None:
    merged = merge_scans(kinect(np.linspace(1.0, 4.0, 640)), urg(5.0))
    cut = kinect_within(merged.scan, merged.source, 3.5)
    r = np.asarray(merged.scan.ranges_m)
    far_kinect = (merged.source == SOURCE_KINECT) & (r > 3.5)
    assert np.any(far_kinect) and np.all(np.isnan(cut.ranges_m[far_kinect]))
    keep = ~far_kinect & np.isfinite(r)
    np.testing.assert_array_equal(cut.ranges_m[keep], r[keep])
