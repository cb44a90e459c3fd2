"""Writers for the outputs of a headless run: TUM trajectories, landmark CSV, metrics JSON."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from core.records import Landmark, Pose2D


def write_tum(path: Path, stamps_s: Sequence[float], poses: Sequence[Pose2D]) -> None:
    """TUM format, `t tx ty tz qx qy qz qw`, readable by evo."""
    with path.open("w", encoding="utf-8") as f:
        for t, p in zip(stamps_s, poses, strict=True):
            half = 0.5 * p.yaw_rad
            f.write(f"{t:.6f} {p.x_m:.6f} {p.y_m:.6f} 0 0 0 {math.sin(half):.9f} {math.cos(half):.9f}\n")


def write_landmarks_csv(path: Path, landmarks: Sequence[Landmark]) -> None:
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["id", "x_m", "y_m", "cov_xx", "cov_xy", "cov_yy", "observations"])
        for lm in landmarks:
            writer.writerow([lm.landmark_id, f"{lm.x_m:.6f}", f"{lm.y_m:.6f}", f"{lm.cov_xx:.9g}",
                             f"{lm.cov_xy:.9g}", f"{lm.cov_yy:.9g}", lm.observations])


def write_metrics(path: Path, metrics: dict[str, Any]) -> None:
    path.write_text(json.dumps(metrics, indent=2, allow_nan=True) + "\n", encoding="utf-8")
