"""The final trajectory: each scan's pose moved with its keyframe (graph) or read off the best particle (rbpf)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from core import hector, rbpf
from core.final_trajectory import Anchor, anchor_of, final_poses
from core.graph_slam import GraphSlamState
from core.params import GridParams, HectorParams
from core.pose_graph_records import from_poses
from core.records import Pose2D
from core.tiled_grid import TiledGrid


def close(a: Pose2D, b: Pose2D) -> bool:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) < 1e-9 and abs(math.remainder(a.yaw_rad - b.yaw_rad,
                                                                                     2 * math.pi)) < 1e-9


def test_a_scan_moves_with_its_keyframe_when_the_graph_is_optimised() -> None:
    tracker = replace(hector.initial_state(HectorParams(), GridParams()), pose=Pose2D(1.5, 0.2, 0.1))
    online = GraphSlamState(tracker=tracker, graph=from_poses([Pose2D(0, 0, 0), Pose2D(1.0, 0.0, 0.0)]),
                            keyframes=(None, None), anchor=Pose2D(1.0, 0.0, 0.0))  # type: ignore[arg-type]
    anchor = anchor_of(online, online.pose)
    assert anchor.key == 1 and close(anchor.motion, Pose2D(0.5, 0.2, 0.1))
    moved = replace(online, graph=from_poses([Pose2D(0, 0, 0), Pose2D(1.0, 0.3, 0.5)]))
    (final,) = final_poses(moved, [anchor])
    assert close(final, Pose2D(1.0, 0.3, 0.5).compose(Pose2D(0.5, 0.2, 0.1)))
    assert not close(final, online.pose)


def test_a_scan_before_the_first_keyframe_keeps_its_pose() -> None:
    state = GraphSlamState()
    anchor = anchor_of(state, Pose2D(0.1, 0.0, 0.0))
    assert anchor.key is None
    assert close(final_poses(state, [anchor])[0], Pose2D(0.1, 0.0, 0.0))


def particle(path: list[tuple[float, Pose2D]], log_weight: float) -> rbpf.Particle:
    node = None
    for stamp, pose in path:
        node = rbpf.PathNode(stamp, pose, node)
    return rbpf.Particle(path[-1][1], TiledGrid(0.05), log_weight, node)


def test_the_final_trajectory_is_the_best_particles_path_at_the_end() -> None:
    straight = [(0.0, Pose2D(0, 0, 0)), (1.0, Pose2D(1.0, 0, 0)), (2.0, Pose2D(2.0, 0, 0))]
    bent = [(0.0, Pose2D(0, 0, 0)), (1.0, Pose2D(1.0, 0.4, 0.2)), (2.0, Pose2D(1.9, 0.8, 0.4))]
    since = Pose2D(0.3, 0.0, 0.0)
    at_one = rbpf.RbpfState((particle(straight[:2], 0.0), particle(bent[:2], -5.0)), since)
    anchor = anchor_of(at_one, at_one.best_pose())
    assert anchor.key == 1.0 and close(anchor.motion, since)
    assert close(anchor.online, Pose2D(1.3, 0.0, 0.0))  # the straight particle was best then
    end = rbpf.RbpfState((particle(straight, -5.0), particle(bent, 0.0)))  # the bent one is best at the end
    (final,) = final_poses(end, [anchor])
    assert close(final, Pose2D(1.0, 0.4, 0.2).compose(since))


def test_hector_trajectories_are_final_as_they_go() -> None:
    state = hector.initial_state(HectorParams(), GridParams())
    anchors = [anchor_of(state, Pose2D(float(x), 0.0, 0.0)) for x in range(3)]
    finals = final_poses(state, anchors)
    np.testing.assert_allclose([p.x_m for p in finals], [0.0, 1.0, 2.0])
    assert all(a.key is None for a in anchors)


@pytest.mark.parametrize("key", [7, 3.5])
def test_an_anchor_the_final_state_does_not_know_keeps_its_online_pose(key: float) -> None:
    state = GraphSlamState(graph=from_poses([Pose2D(0, 0, 0)]))
    (final,) = final_poses(state, [Anchor(Pose2D(0.2, 0.1, 0.0), key, Pose2D(1.0, 0.0, 0.0))])
    assert close(final, Pose2D(0.2, 0.1, 0.0))
