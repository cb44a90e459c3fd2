"""A closure in a run of closures must agree with the estimate the run already made (`consistent`)."""

from __future__ import annotations

import numpy as np
import pytest

from core.graph_loops import LoopCheck, consistent
from core.params import GraphParams
from core.pose_graph_records import Edge, PoseGraph, from_poses
from core.records import Pose2D
from core.scan_match import MatchResult

PARAMS = GraphParams()
GUESS = Pose2D(0.5, 0.1, 0.02)  # keyframe 30 seen from keyframe 2, by the estimate


def check(shift_m: float, turn_rad: float = 0.0, j: int = 30) -> LoopCheck:
    pose = GUESS.compose(Pose2D(shift_m, 0.0, turn_rad))
    result = MatchResult(pose, np.eye(3), np.eye(3), 0.9, 0.0, 100, 3, 0.1, True)
    return LoopCheck(2, j, GUESS, result, True, "accepted")


def graph(loop_at: int | None, enabled: bool = True) -> PoseGraph:
    poses = [Pose2D(0.3 * k, 0.0, 0.0) for k in range(31)]
    edges = [Edge(k, k + 1, Pose2D(0.3, 0.0, 0.0), np.eye(3)) for k in range(30)]
    if loop_at is not None:
        edges.append(Edge(1, loop_at, Pose2D(0.2, 0.0, 0.0), np.eye(3), "loop", enabled))
    return from_poses(poses, edges)


def test_the_first_closure_of_a_run_may_make_a_large_correction() -> None:
    assert consistent(check(0.6), graph(None), PARAMS).accepted
    assert consistent(check(0.6), graph(15), PARAMS).accepted  # the last closure is 15 keyframes old


@pytest.mark.parametrize(("shift_m", "turn_rad"), [(0.6, 0.0), (0.0, 0.1)])
def test_a_closure_that_slid_within_a_run_is_rejected(shift_m: float, turn_rad: float) -> None:
    out = consistent(check(shift_m, turn_rad), graph(25), PARAMS)
    assert not out.accepted and out.reason == "inconsistent"


def test_a_closure_that_agrees_with_the_run_is_kept() -> None:
    assert consistent(check(0.05, 0.01), graph(25), PARAMS).accepted


def test_a_closure_the_operator_rejected_starts_no_run() -> None:
    assert consistent(check(0.6), graph(25, enabled=False), PARAMS).accepted


def test_a_rejected_check_stays_rejected_and_zero_turns_the_rule_off() -> None:
    rejected = LoopCheck(2, 30, GUESS, check(0.0).result, False, "score")
    assert consistent(rejected, graph(25), PARAMS) is rejected
    off = GraphParams(loop_run_keyframes=0)
    assert consistent(check(0.6), graph(25), off).accepted
