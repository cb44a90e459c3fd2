"""The graph backend's front end on a synthetic room: keyframes, a loop closure, a wrong candidate,
rejecting and restoring a closure, and g2o export."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core import graph_slam
from core.graph_loops import candidate_submap, verify
from core.graph_slam import GraphSlamState, export_graph, reject_closure, step
from core.hector import ScanInput, sensor_points
from core.params import GraphParams, GridParams, HectorParams
from core.records import OdomDelta, Pose2D, Scan, frozen_array
from drivers.logs.g2o_write import read_pose_graph, write_g2o

GRID = GridParams(resolution_m=0.05, beam_step=2)
# The tracker follows the (drifting) wheels almost blindly, so the trajectory drifts and only
# a loop closure can bring it back; a real tracker would drift less, for the same reason.
BLIND = HectorParams(odom_sigma_xy_m=0.0005, odom_sigma_per_m=0.0, odom_sigma_yaw_rad=0.0005, odom_sigma_per_rad=0.0,
                     residual_sigma=1.0)
PARAMS = GraphParams(loop_random_k=0)


def room_scan(pose: Pose2D, half_w: float = 3.013, half_h: float = 2.021,
              pillars: tuple[tuple[float, float], ...] = ((1.007, 0.813), (-1.6, -0.4)), beams: int = 180) -> Scan:
    """Ray cast a rectangular room with square pillars (0.3 m) from a pose: a 360-degree laser scan."""
    angles = np.linspace(-math.pi, math.pi, beams, endpoint=False)
    segments = [((-half_w, -half_h), (half_w, -half_h)), ((half_w, -half_h), (half_w, half_h)),
                ((half_w, half_h), (-half_w, half_h)), ((-half_w, half_h), (-half_w, -half_h))]
    for px, py in pillars:
        c = [(px - 0.15, py - 0.15), (px + 0.15, py - 0.15), (px + 0.15, py + 0.15), (px - 0.15, py + 0.15)]
        segments += [(c[k], c[(k + 1) % 4]) for k in range(4)]
    p = np.array([s[0] for s in segments])
    e = np.array([s[1] for s in segments]) - p
    d = np.column_stack((np.cos(angles + pose.yaw_rad), np.sin(angles + pose.yaw_rad)))  # (B, 2)
    w = p[None, :, :] - np.array([pose.x_m, pose.y_m])[None, None, :]  # (1, S, 2)
    den = d[:, None, 0] * -e[None, :, 1] + d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * -e[None, :, 1] + w[..., 1] * e[None, :, 0]) / den
        u = (d[:, None, 0] * w[..., 1] - d[:, None, 1] * w[..., 0]) / den
    t = np.where((np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
    return Scan(0.0, frozen_array(angles), frozen_array(t.min(axis=1)), 0.02, 10.0)


def loop_path(step_m: float = 0.1, turn_rad: float = 0.15) -> list[Pose2D]:
    """A 3.6 x 2.4 m rectangle around the room's centre, counter-clockwise, and 1 m past the start."""
    poses = [Pose2D(-1.8, -1.2, 0.0)]
    for length in (3.6, 2.4, 3.6, 2.4, 1.0):
        for _ in range(round(length / step_m)):
            poses.append(poses[-1].compose(Pose2D(step_m, 0.0, 0.0)))
        if length == 1.0:
            break
        for _ in range(round((math.pi / 2) / turn_rad)):
            poses.append(poses[-1].compose(Pose2D(0.0, 0.0, (math.pi / 2) / round((math.pi / 2) / turn_rad))))
    return poses


def drive(truth: list[Pose2D], yaw_scale: float, params: GraphParams = PARAMS, hector: HectorParams = BLIND,
          ) -> tuple[list[GraphSlamState], list[int]]:
    """Every state along the path, and the path index of each keyframe; odometry turns `yaw_scale` too far."""
    state = GraphSlamState()
    states = []
    keyframe_at: list[int] = []
    for k, pose in enumerate(truth):
        rel = pose.relative_to(truth[k - 1]) if k else Pose2D(0.0, 0.0, 0.0)
        odom = OdomDelta(0.1 * k, rel.x_m, rel.y_m, rel.yaw_rad * yaw_scale)
        scan = dataclasses.replace(room_scan(pose), stamp_s=0.1 * k)
        n = len(state.keyframes)
        state = step(state, ScanInput(scan, odom), params, hector, GRID)
        if len(state.keyframes) > n:
            keyframe_at.append(k)
        states.append(state)
    return states, keyframe_at


def in_start_frame(truth: list[Pose2D]) -> np.ndarray:
    return np.array([[p.x_m, p.y_m, p.yaw_rad] for p in (q.relative_to(truth[0]) for q in truth)])


def keyframe_error(state: GraphSlamState, truth_rows: np.ndarray) -> float:
    poses = np.asarray(state.graph.poses)
    return float(np.sqrt(np.mean(np.sum((poses[:, :2] - truth_rows[: len(poses), :2]) ** 2, axis=1))))


@pytest.fixture(scope="module")
def loop_run() -> tuple[list[Pose2D], list[GraphSlamState], list[int]]:
    truth = loop_path()
    states, keyframe_at = drive(truth, yaw_scale=1.03)
    return truth, states, keyframe_at


def test_keyframes_by_distance_and_by_angle() -> None:
    straight = [Pose2D(-2.0 + 0.05 * k, -1.0, 0.0) for k in range(41)]
    turning = [straight[-1].compose(Pose2D(0.0, 0.0, 0.1 * k)) for k in range(1, 16)]
    states, at = drive(straight + turning, yaw_scale=1.0, hector=HectorParams())
    poses = np.asarray(states[-1].graph.poses)
    forward = [k for k, i in enumerate(at) if i <= 40]
    gaps = np.diff(poses[forward, 0])
    assert len(forward) == 7  # at 0, 0.3, ..., 1.8 m of 2 m
    np.testing.assert_allclose(gaps, 0.3, atol=0.06)
    assert np.all(gaps >= 0.3 - 0.01)
    turning_at = [k for k, i in enumerate(at) if i > 40]
    assert len(turning_at) == 3  # at 0.4, 0.8 and 1.2 rad of 1.5 rad: the first 0.1 rad step past 0.35 rad
    np.testing.assert_allclose(np.diff(poses[[forward[-1], *turning_at], 2]), 0.4, atol=0.03)
    assert len(states[-1].graph.edges) == len(at) - 1  # a chain of odometry edges, no loop


def test_a_loop_closes_and_the_error_drops(loop_run: tuple[list[Pose2D], list[GraphSlamState], list[int]]) -> None:
    truth, states, keyframe_at = loop_run
    rows = in_start_frame(truth)
    first = next(k for k, s in enumerate(states) if s.loops_accepted > 0)
    before = states[first - 1]
    final = states[-1]
    kf_truth = rows[keyframe_at]
    drift = keyframe_error(before, kf_truth)
    assert drift > 0.1  # the odometry's 3 % turn error drifted the loop
    assert final.loops_accepted >= 1 and final.optimisations >= 1
    assert keyframe_error(final, kf_truth) < 0.4 * drift
    loops = [e for e in final.graph.edges if e.kind == "loop"]
    assert all(e.j - e.i >= PARAMS.loop_min_age for e in loops)
    report = final.last_report
    assert report is not None and report.chi2_final <= report.chi2_initial
    view = graph_slam.graph_view(final, BLIND)
    assert view.graph_nodes is not None and view.graph_nodes.shape == (len(final.keyframes), 3)
    assert view.graph_edge_kinds is not None and int(np.sum(view.graph_edge_kinds == 1)) == len(loops)
    assert final.finest() is not None


def straight_run_submap() -> tuple[list[Pose2D], list[int], GraphSlamState, tuple[Any, ...]]:
    """A 3 m straight drive through the room, and the loop-check submap around its keyframe 2."""
    truth = [Pose2D(-1.0 + 0.1 * k, 0.0, 0.0) for k in range(30)]
    states, at = drive(truth, yaw_scale=1.0, hector=HectorParams())
    state = states[-1]
    poses = np.asarray(state.graph.poses)
    levels = candidate_submap(state.keyframes, poses, 2, len(poses) - 1, PARAMS, HectorParams(), GRID)
    return truth, at, state, tuple(levels)


def test_a_different_place_is_rejected_by_the_score() -> None:
    """A submap of the room, matched with a scan from another room said to be at the same place."""
    truth, at, state, levels = straight_run_submap()
    here = truth[at[2]]  # keyframe 2 in the room's frame
    same = room_scan(here.compose(Pose2D(0.05, -0.03, 0.02)))
    other = room_scan(here, half_w=2.2, half_h=2.9, pillars=((0.5, -0.8),))
    guess = Pose2D(0.0, 0.0, 0.0)

    def check(scan: Scan) -> graph_slam.LoopCheck:
        points = sensor_points(ScanInput(scan, OdomDelta(0.0, 0.0, 0.0, 0.0)), 12.0)
        return verify(levels, points, guess, 2, 29, PARAMS, HectorParams())

    right, wrong = check(same), check(other)
    assert right.accepted and right.result.score >= PARAMS.loop_min_score
    assert abs(right.result.pose.x_m - 0.05) < 0.03 and abs(right.result.pose.y_m + 0.03) < 0.03
    assert not wrong.accepted and wrong.reason == "score" and wrong.result.score < PARAMS.loop_min_score


def test_a_scan_that_saw_nothing_is_no_closure_and_no_crash() -> None:
    """A Kinect-like crop of a laser scan can keep no beam at all: such a keyframe is never matched for a loop."""
    truth, _, state, levels = straight_run_submap()
    check = verify(levels, np.zeros((0, 2)), Pose2D(0.0, 0.0, 0.0), 2, 29, PARAMS, HectorParams())
    assert not check.accepted and check.reason == "too few points"
    blind = dataclasses.replace(room_scan(truth[-1]), ranges_m=frozen_array(np.full(180, np.nan)), stamp_s=3.0)
    after = step(state, ScanInput(blind, OdomDelta(3.0, 0.4, 0.0, 0.0)), PARAMS, HectorParams(), GRID)
    assert len(after.keyframes) == len(state.keyframes) + 1  # the blind scan still becomes a keyframe


def test_reject_then_restore_gives_back_the_poses(
        loop_run: tuple[list[Pose2D], list[GraphSlamState], list[int]]) -> None:
    state = loop_run[1][-1]
    loops = [k for k, e in enumerate(state.graph.edges) if e.kind == "loop"]
    poses = np.asarray(state.graph.poses)
    rejected = state
    for k in loops:  # all closures out: the trajectory falls back towards the drifted one
        rejected = reject_closure(rejected, k, True, PARAMS, BLIND, GRID)
    assert not any(rejected.graph.edges[k].enabled for k in loops)
    assert np.abs(np.asarray(rejected.graph.poses) - poses).max() > 0.05
    kinds = graph_slam.graph_view(rejected, BLIND).graph_edge_kinds
    assert kinds is not None and set(kinds[loops].tolist()) == {2}
    restored = rejected
    for k in loops:
        restored = reject_closure(restored, k, False, PARAMS, BLIND, GRID)
    np.testing.assert_allclose(np.asarray(restored.graph.poses), poses, atol=2e-3)
    with pytest.raises(ValueError, match="only loop closures"):
        reject_closure(state, 0, True, PARAMS, BLIND, GRID)


def test_export_round_trips_through_g2o(loop_run: tuple[list[Pose2D], list[GraphSlamState], list[int]],
                                        tmp_path: Path) -> None:
    state = loop_run[1][-1]
    loop = next(k for k, e in enumerate(state.graph.edges) if e.kind == "loop")
    state = reject_closure(state, loop, True, PARAMS, BLIND, GRID)
    graph = export_graph(state)
    write_g2o(tmp_path / "graph.g2o", graph)
    back = read_pose_graph(tmp_path / "graph.g2o").graph
    np.testing.assert_array_equal(back.poses, graph.poses)
    enabled = [e for e in graph.edges if e.enabled]
    assert len(back.edges) == len(enabled) == len(graph.edges) - 1
    for a, b in zip(enabled, back.edges, strict=True):
        assert (a.i, a.j, a.measurement) == (b.i, b.j, b.measurement)
        np.testing.assert_array_equal(a.information, b.information)
    assert "# DISABLED EDGE_SE2" in (tmp_path / "graph.g2o").read_text()
