"""The simulated laser: what a beam at 0.30 m sees in a world (seed 004's boxes, people, glass, the mount)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.records import Pose2D
from drivers.sim.laser import SimLaserModel, render_scan, true_ranges
from drivers.sim.world import compile_world

ROOM = [[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0], [-3.0, -3.0]]
ORIGIN = Pose2D(0.0, 0.0, 0.0)


def beam_toward(model: SimLaserModel, pose: Pose2D, x: float, y: float) -> int:
    """Index of the beam pointing (in the world) at (x, y) from the laser on a robot at `pose`."""
    laser = pose.compose(model.mount)
    bearing = math.atan2(y - laser.y_m, x - laser.x_m) - laser.yaw_rad
    diff = np.angle(np.exp(1j * (model.angles_rad() - bearing)))
    return int(np.argmin(np.abs(diff)))


def test_defaults_are_seed_004s_backward_270_degree_laser() -> None:
    model = SimLaserModel()
    assert (model.beams, model.fov_deg) == (769, pytest.approx(270.0))
    assert math.degrees(model.step_rad) == pytest.approx(0.352, abs=1e-3)
    assert (model.mount_yaw_rad, model.height_m, model.range_min_m, model.range_max_m) == (math.pi, 0.30, 0.02, 5.6)
    assert SimLaserModel.urg_04lx().beams == 682


def test_the_laser_sees_the_tall_box_and_misses_the_low_one() -> None:
    world = compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}],
                           "box": [{"center": [-1.2, 0.8], "size_m": [0.4, 0.4], "height_m": 0.19},
                                   {"center": [-1.2, -0.8], "size_m": [0.27, 0.27], "height_m": 0.39}]})
    model = SimLaserModel()
    ranges = true_ranges(world, ORIGIN, 0.0, model)
    tall, low = beam_toward(model, ORIGIN, -1.2, -0.8), beam_toward(model, ORIGIN, -1.2, 0.8)
    assert ranges[tall] < math.hypot(1.2, 0.8)  # the near face of the 0.39 m box
    assert ranges[low] > 2.5  # straight past the 0.19 m box to the wall


def test_people_block_the_beam_and_glass_lets_it_through() -> None:
    world = compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}],
                           "glass": [{"points": [[-1.0, -3.0], [-1.0, -0.5]]}],
                           "person": [{"path": [[-1.5, 1.0], [-1.5, 1.001]], "speed_mps": 0.001, "player": 1}]})
    model = SimLaserModel()
    ranges = true_ranges(world, ORIGIN, 0.0, model)
    assert ranges[beam_toward(model, ORIGIN, -1.5, 1.0)] == pytest.approx(math.hypot(1.5, 1.0) - 0.2, abs=0.02)
    assert ranges[beam_toward(model, ORIGIN, -3.0, -1.5)] == pytest.approx(math.hypot(3.0, 1.5), abs=0.05)


def test_mount_and_pose_place_the_rays() -> None:
    world = compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}]})
    model = SimLaserModel(mount_x_m=-0.1)
    pose = Pose2D(0.5, 0.0, math.pi / 2)  # facing +y: the backward laser looks along -y
    middle = model.beams // 2
    assert model.angles_rad()[middle] == 0.0
    assert true_ranges(world, pose, 0.0, model)[middle] == pytest.approx(3.0 - 0.1)


def test_rendered_scans_are_noisy_seeded_rep117_and_read_only() -> None:
    world = compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": [[-9, -9], [9, -9], [9, 9],
                                                                                    [-9, 9], [-9, -9]]}]})
    model = SimLaserModel(dropout=0.1)
    a = render_scan(world, ORIGIN, 0.0, model, np.random.default_rng(5))
    b = render_scan(world, ORIGIN, 0.0, model, np.random.default_rng(5))
    np.testing.assert_array_equal(a.ranges_m, b.ranges_m)
    assert np.all(np.isposinf(a.ranges_m) | np.isnan(a.ranges_m))  # walls 9 m away: beyond 5.6 m
    assert 0.03 < np.mean(np.isnan(a.ranges_m)) < 0.2
    assert not a.ranges_m.flags.writeable and a.stamp_s == 0.0
    near = render_scan(compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}]}),
                       ORIGIN, 0.0, SimLaserModel(noise_m=0.005, noise_fraction=0.0), np.random.default_rng(1))
    truth = true_ranges(compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}]}),
                        ORIGIN, 0.0, SimLaserModel())
    assert np.std(near.ranges_m - truth) == pytest.approx(0.005, rel=0.15)
