"""SimLab with a laser: scans at 10 Hz at the true pose, the lab's 0.39 m box seen and its 0.19 m box missed."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from core.records import Pose2D, Scan
from drivers.sim.lab import SimLab
from drivers.sim.laser import SimLaserModel
from drivers.sim.world import load_world

TALL_BOX = ((5.2, 0.5), (0.25, 0.2))  # resources/worlds/lab.toml: centre, half sizes; 0.39 m high
LOW_BOX = ((2.3, 3.0), (0.2, 0.15))  # 0.19 m high


def _endpoints(scan: Scan, pose: Pose2D, mount: Pose2D) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    laser = pose.compose(mount)
    a = np.asarray(scan.angles_rad) + laser.yaw_rad
    r = np.asarray(scan.ranges_m)
    return laser.x_m + r * np.cos(a), laser.y_m + r * np.sin(a), a


def _in_box(x: np.ndarray, y: np.ndarray, box: tuple[tuple[float, float], tuple[float, float]]) -> int:
    (cx, cy), (hx, hy) = box
    inside = np.isfinite(x) & (np.abs(x - cx) <= hx + 0.05) & (np.abs(y - cy) <= hy + 0.05)
    return int(inside.sum())


def test_a_laser_scan_every_third_frame_at_the_true_pose() -> None:
    lab = SimLab(load_world("lab"), 1, laser=SimLaserModel())
    ticks = [lab.tick(0.2, 0.3) for _ in range(9)]
    assert [t.laser is not None for t in ticks] == [True, False, False] * 3
    first = ticks[0].laser
    assert first is not None and first.stamp_s == ticks[0].frame.stamp_s and len(first.ranges_m) == 769
    assert not first.ranges_m.flags.writeable


def test_without_a_laser_the_lab_is_unchanged() -> None:
    plain, mounted = SimLab(load_world("lab"), 4), SimLab(load_world("lab"), 4, laser=SimLaserModel())
    for _ in range(4):
        a, b = plain.tick(0.3, 0.2), mounted.tick(0.3, 0.2)
        assert a.laser is None
        assert np.array_equal(a.frame.depth_mm, b.frame.depth_mm) and a.odom == b.odom and a.truth == b.truth


def test_the_laser_sees_the_tall_box_and_not_the_low_one_in_the_lab() -> None:
    world = load_world("lab")
    pose = Pose2D(4.0, 3.5, 0.0)  # facing east: the laser looks back over both boxes
    lab = SimLab(replace(world, start=pose), 1, laser=SimLaserModel())
    tick = lab.tick(0.0, 0.0)
    assert tick.laser is not None and lab.laser is not None
    x, y, a = _endpoints(tick.laser, tick.truth.pose, lab.laser.mount)
    assert _in_box(x, y, TALL_BOX) >= 10
    assert _in_box(x, y, LOW_BOX) == 0
    # ... although beams pass right over it, to something behind
    (cx, cy), _ = LOW_BOX
    bearing = math.atan2(cy - pose.y_m, cx - pose.x_m)
    towards = np.abs((a - bearing + math.pi) % (2 * math.pi) - math.pi) < 0.05
    beyond = np.asarray(tick.laser.ranges_m) > math.hypot(cx - pose.x_m, cy - pose.y_m) + 0.3
    assert np.sum(towards & beyond) >= 5
