"""The people-on-paths check used by the mapping accuracy tests must be able to fail."""

from __future__ import annotations

import numpy as np

from core.records import Landmark
from drivers.kinect.evaluate import landmarks_on_paths
from drivers.sim.world import load_world


def test_the_path_check_can_fail() -> None:
    """The check itself, on landmarks placed by hand: one on a walking line counts, one on a chair leg does not.

    (A loop run without any blanking made a person-landmark on older settings and none on the current ones,
    so a simulated run is no reliable way to show that the check can fail.)
    """
    world = load_world("lab")
    on_path = world.people[0].path_xy_m[0] + [0.3, 0.0]  # a point on the first person's first leg
    leg = world.spike_truth_xy_m[0]
    inverse = world.start.inverse()

    def landmark(i: int, xy: np.ndarray) -> Landmark:
        x, y = inverse.transform_point(float(xy[0]), float(xy[1]))
        return Landmark(i, x, y, 1e-4, 0.0, 1e-4, 10)

    assert landmarks_on_paths((landmark(0, on_path),), world) == 1
    assert landmarks_on_paths((landmark(1, leg),), world) == 0
