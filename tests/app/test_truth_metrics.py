"""metrics.json's accuracy part: every trajectory in the frame of its own first pose."""

from __future__ import annotations

import math

import numpy as np

from app.headless import RunRecord, truth_metrics
from core.records import Landmark, Pose2D


def path_from(origin: Pose2D, steps: int) -> list[Pose2D]:
    """A drive forward with a gentle left turn, from `origin`."""
    poses, pose = [], origin
    for _ in range(steps):
        pose = pose.compose(Pose2D(0.05, 0.0, 0.01))
        poses.append(pose)
    return poses


def record_of(truth: list[Pose2D], estimate: list[Pose2D]) -> RunRecord:
    return RunRecord(stamps_s=[0.1 * i for i in range(len(truth))], truth=truth, estimate=estimate,
                     odometry=estimate, covariances=[np.eye(3) * 1e-4] * len(truth))


def test_an_estimate_right_from_its_first_pose_scores_zero() -> None:
    truth = path_from(Pose2D(4.0, 2.0, 0.7), 200)  # world frame
    # The estimate starts where the first frame's odometry put it: 1 cm on and 0.3 degrees off the truth,
    # and is exact relative to that first pose ever after.
    first = Pose2D(0.01, 0.0, math.radians(0.3))
    estimate = [first.compose(p.relative_to(truth[0])) for p in truth]
    landmark_world = Pose2D(6.0, 3.0, 0.0)
    landmark_est = first.compose(landmark_world.relative_to(truth[0]))
    mapped = (Landmark(0, landmark_est.x_m, landmark_est.y_m, 1e-4, 0.0, 1e-4, 5),)
    m = truth_metrics(record_of(truth, estimate), mapped, np.array([[6.0, 3.0]]))
    assert m["ate_rmse_m"]["slam"] < 1e-9
    assert m["landmark_err_median_m"] < 1e-9
    assert abs(m["final_yaw_err_deg"]) < 1e-9


def test_a_heading_that_goes_wrong_later_counts() -> None:
    truth = path_from(Pose2D(0.0, 0.0, 0.0), 200)
    # Right for 100 frames, then 1 degree off for the rest.
    estimate = truth[:100] + [truth[99].compose(Pose2D(0.0, 0.0, math.radians(1.0))).compose(p.relative_to(truth[99]))
                              for p in truth[100:]]
    m = truth_metrics(record_of(truth, estimate), (), None)
    assert m["ate_rmse_m"]["slam"] > 0.02
    assert abs(m["final_yaw_err_deg"] - 1.0) < 1e-6


def test_without_truth_for_every_frame_the_metrics_are_nan() -> None:
    truth = path_from(Pose2D(0.0, 0.0, 0.0), 10)
    m = truth_metrics(record_of(truth[:5], truth), (), None)
    assert math.isnan(m["ate_rmse_m"]["slam"]) and math.isnan(m["nees_mean"])
