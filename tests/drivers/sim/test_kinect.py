"""The simulated Kinect: SDK layout, range limits, glass, people, and noise growing with z^2."""

from __future__ import annotations

import numpy as np

from core.records import Pose2D
from drivers.sim.kinect import KinectModel, SimKinect
from drivers.sim.world import compile_world


def room(distance_m: float, extra: dict | None = None) -> dict:
    tree = {"start": {"x_m": 0.0, "y_m": 0.0},
            "wall": [{"points": [[distance_m, -20.0], [distance_m, 20.0]]}]}
    tree.update(extra or {})
    return tree


def centre_depth_mm(world_tree: dict, seed: int = 0, frames: int = 1) -> np.ndarray:
    kinect = SimKinect(compile_world(world_tree), np.random.default_rng(seed))
    return np.array([kinect.render(Pose2D(0, 0, 0), 0.0)[0][200:280, 280:360] >> 3 for _ in range(frames)])


def test_wall_depth_is_optical_z_in_mm() -> None:
    depth = centre_depth_mm(room(2.0))
    assert abs(np.median(depth) - 2000) < 10


def test_too_near_and_too_far_read_zero() -> None:
    assert np.all(centre_depth_mm(room(0.5)) == 0)
    assert np.all(centre_depth_mm(room(4.6)) == 0)


def test_noise_and_quantisation_grow_with_z_squared() -> None:
    near = centre_depth_mm(room(1.0), frames=3).astype(float)
    far = centre_depth_mm(room(3.0), frames=3).astype(float)
    ratio = far.std() / near.std()
    assert 5.0 < ratio < 14.0  # 9 in theory
    assert abs(far.std() - 1.4 * 9) < 6.0  # about 1.4 mm x z^2 (plus the 1/8 px steps)
    steps_far = np.diff(np.unique(far))
    assert np.median(steps_far) > 10  # the 1/8-pixel disparity step is ~26 mm at 3 m


def test_glass_reads_zero_and_people_carry_player_index() -> None:
    tree = room(3.0, {"glass": [{"points": [[2.0, -0.3], [2.0, 0.3]], "z_min_m": 0.0, "z_max_m": 2.6}]})
    assert np.all(centre_depth_mm(tree)[0][:, 30:50] == 0)
    people = room(3.0, {"person": [{"player": 4, "path": [[1.5, 0.0], [1.5, 0.0001]], "speed_mps": 0.01}]})
    kinect = SimKinect(compile_world(people), np.random.default_rng(0))
    raw, _ = kinect.render(Pose2D(0, 0, 0), 0.0)
    assert np.all((raw[240, 318:322] & 7) == 4)
    assert np.all((raw[240, :50] & 7) == 0)


def test_glancing_surfaces_read_zero() -> None:
    # A wall running almost along the rays (y = 0.1 + 0.05 x) is hit 84-87 degrees from its normal.
    tree = {"start": {"x_m": 0, "y_m": 0}, "wall": [{"points": [[1.0, 0.15], [4.0, 0.3]]}]}
    columns = slice(250, 300)  # bearings of about 2.5-6.5 degrees to the left
    default = SimKinect(compile_world(tree), np.random.default_rng(0), KinectModel())
    lenient = SimKinect(compile_world(tree), np.random.default_rng(0), KinectModel(glancing_limit_deg=89.9))
    assert np.count_nonzero(default.render(Pose2D(0, 0, 0), 0.0)[0][240, columns] >> 3) == 0
    assert np.count_nonzero(lenient.render(Pose2D(0, 0, 0), 0.0)[0][240, columns] >> 3) > 15
