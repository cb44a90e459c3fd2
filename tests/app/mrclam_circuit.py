"""A small synthetic MRCLAM folder for the window tests: robots driving circles among five surveyed posts."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

POSTS = {6: (3.0, 0.5), 7: (0.5, 2.5), 8: (-2.0, 1.0), 9: (-1.0, -2.0), 10: (2.0, -2.0)}
BARCODES = {1: 5, 2: 14, 6: 72, 7: 27, 8: 54, 9: 70, 10: 36}  # subject -> barcode (1, 2: robots)


def write_circuit(folder: Path, robots: tuple[int, ...] = (1, 2), seconds: float = 60.0,
                  surveyed: bool = True) -> Path:
    """Robots driving circles among five posts, sighted at 4 Hz within 6 m and 1.2 rad (seeded noise);
    without `surveyed` the folder has no Landmark_Groundtruth.dat (nothing to score the map against)."""
    folder.mkdir()
    (folder / "Barcodes.dat").write_text("".join(f"{s} {b}\n" for s, b in BARCODES.items()))
    if surveyed:
        (folder / "Landmark_Groundtruth.dat").write_text("".join(f"{s} {x} {y} 0 0\n"
                                                                 for s, (x, y) in POSTS.items()))
    rng = np.random.default_rng(7)
    for robot in robots:
        t = np.arange(0.0, seconds, 0.02)
        v, w = 0.3, 0.3 / (1.0 + 0.5 * robot)
        yaw = w * t
        x, y = v / w * np.sin(yaw), v / w * (1.0 - np.cos(yaw))
        (folder / f"Robot{robot}_Odometry.dat").write_text("".join(f"{a:.3f} {v} {w:.5f}\n" for a in t))
        rows = []
        for k in range(0, len(t), 12):
            for subject, (px, py) in POSTS.items():
                dx, dy = px - x[k], py - y[k]
                r, b = math.hypot(dx, dy), math.remainder(math.atan2(dy, dx) - yaw[k], 2 * math.pi)
                if r < 6.0 and abs(b) < 1.2:
                    rows.append(f"{t[k]:.3f} {BARCODES[subject]} {r + rng.normal(0, 0.02):.4f} "
                                f"{b + rng.normal(0, 0.005):.4f}\n")
        (folder / f"Robot{robot}_Measurement.dat").write_text("".join(rows))
    return folder
