"""Headless runs: the simulator (or later a replay) through the pipeline, measured and written out."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from core import metrics
from core.params import SlamParams
from core.pipeline import SlamState, StepInputs, StepResult, step
from core.records import Pose2D
from drivers import export
from drivers.sim.drive_script import DriveScript
from drivers.sim.lab import FRAME_DT_S, SimLab

log = logging.getLogger(__name__)
BACKENDS = ("ekf-spikes",)


@dataclass
class RunRecord:
    """What a run collects per frame (owned by the run loop only)."""

    stamps_s: list[float] = field(default_factory=list)
    truth: list[Pose2D] = field(default_factory=list)
    estimate: list[Pose2D] = field(default_factory=list)
    odometry: list[Pose2D] = field(default_factory=list)
    covariances: list[np.ndarray] = field(default_factory=list)
    expected_visible: int = 0
    redetected: int = 0
    timings: dict[str, list[float]] = field(default_factory=dict)

    def add(self, result: StepResult, truth: Pose2D, visible: int) -> None:
        self.stamps_s.append(result.stamp_s)
        self.truth.append(truth)
        self.estimate.append(result.pose)
        self.odometry.append(result.odom_pose)
        self.covariances.append(np.asarray(result.pose_cov))
        self.expected_visible += visible
        self.redetected += min(visible, sum(1 for o in result.observations if o.landmark_id >= 0))
        for name, ms in result.timings_ms.items():
            self.timings.setdefault(name, []).append(ms)


def visible_landmarks(result: StepResult, hfov_deg: float, min_m: float, max_m: float) -> int:
    """How many confirmed landmarks the estimate says are in the camera's view (occlusion ignored)."""
    if not result.landmarks:
        return 0
    p = result.pose
    xy = np.array([[lm.x_m, lm.y_m] for lm in result.landmarks]) - [p.x_m, p.y_m]
    r = np.hypot(xy[:, 0], xy[:, 1])
    b = np.abs((np.arctan2(xy[:, 1], xy[:, 0]) - p.yaw_rad + math.pi) % (2 * math.pi) - math.pi)
    return int(np.sum((r >= min_m) & (r <= max_m) & (b <= math.radians(hfov_deg / 2.0) * 0.9)))


def run_sim(lab: SimLab, script: DriveScript, seconds: float, params: SlamParams,
            progress: Callable[[int, int], None] | None = None) -> tuple[RunRecord, SlamState]:
    frames = int(round(seconds / FRAME_DT_S))
    state = SlamState()
    record = RunRecord()
    model = lab.kinect.model
    for index in range(frames):
        v, omega = script.command_at(index * FRAME_DT_S)
        tick = lab.tick(v, omega)
        state, result = step(state, StepInputs(tick.frame, tick.odom, lab.intrinsics), params)
        record.add(result, tick.truth.pose, visible_landmarks(result, model.hfov_deg, model.min_range_m,
                                                              model.max_range_m))
        if progress is not None:
            progress(index + 1, frames)
    return record, state


def summarise(record: RunRecord, state: SlamState, spike_truth_xy: np.ndarray, start: Pose2D,
              wall_s: float, extra: dict[str, Any]) -> dict[str, Any]:
    truth = metrics.to_start_frame(record.truth)
    # The estimate's frame is the robot's start pose; compare with truth in its own start frame,
    # with the sample before any motion as the common origin.
    est = metrics.as_array(record.estimate)
    odo = metrics.as_array(record.odometry)
    cov = np.array(record.covariances)
    nees = metrics.nees(est, truth, cov) if len(est) else np.zeros(0)
    first = record.truth[0] if record.truth else start
    truth_lm = np.array([Pose2D(x, y, 0.0).relative_to(first) for x, y in spike_truth_xy])
    truth_lm_xy = np.array([[p.x_m, p.y_m] for p in truth_lm]).reshape(-1, 2)
    est_lm = np.array([[lm.x_m, lm.y_m] for lm in _landmarks(state)]).reshape(-1, 2)
    lm_err = metrics.landmark_errors_m(est_lm, truth_lm_xy)
    out: dict[str, Any] = {
        "frames": len(record.stamps_s),
        "wall_s": round(wall_s, 3),
        "ate_rmse_m": {"odom": metrics.ate_rmse_m(odo, truth), "slam": metrics.ate_rmse_m(est, truth)},
        "heading_err_pct": {"odom": metrics.heading_err_pct(odo, truth), "slam": metrics.heading_err_pct(est, truth)},
        "landmarks": len(est_lm),
        "nees_mean": float(np.mean(nees)) if nees.size else math.nan,
        "redetection_rate": record.redetected / record.expected_visible if record.expected_visible else math.nan,
        "landmark_err_median_m": float(np.median(lm_err)) if lm_err.size else math.nan,
        "final_yaw_err_deg": math.degrees(float(est[-1, 2] - truth[-1, 2])) if len(est) else math.nan,
        "median_ms": {name: float(np.median(v)) for name, v in sorted(record.timings.items())},
    }
    out.update(extra)
    return out


def _landmarks(state: SlamState) -> list[Any]:
    from core.pipeline import landmarks_of

    return list(landmarks_of(state))


def write_outputs(out_dir: Path, record: RunRecord, state: SlamState, summary: dict[str, Any]) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    export.write_tum(out_dir / "trajectory_est.tum", record.stamps_s, record.estimate)
    export.write_tum(out_dir / "trajectory_odom.tum", record.stamps_s, record.odometry)
    first = record.truth[0] if record.truth else Pose2D(0, 0, 0)
    export.write_tum(out_dir / "trajectory_truth.tum", record.stamps_s, [p.relative_to(first) for p in record.truth])
    export.write_landmarks_csv(out_dir / "landmarks.csv", _landmarks(state))
    export.write_metrics(out_dir / "metrics.json", summary)


def timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start
