"""The MRCLAM reader moves each sighting back by the camera's delay, read off the log unless given."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drivers.logs.mrclam import MrclamReader
from drivers.logs.records import LandmarkSighting


def write_wiggle(folder: Path, delay_s: float) -> None:
    """Robot 1 turning back and forth in place before three posts; its camera stamps frames `delay_s` late."""
    folder.mkdir()
    (folder / "Barcodes.dat").write_text("1 5\n6 72\n7 27\n8 54\n")
    (folder / "Landmark_Groundtruth.dat").write_text("6 3 0.5 0 0\n7 2 -1.5 0 0\n8 4 1.5 0 0\n")
    t = np.arange(0.0, 90.0, 0.02)
    rate = 0.6 * np.sin(2 * math.pi * t / 6.0)
    heading = np.concatenate([[0.0], np.cumsum(rate[:-1] * 0.02)])
    (folder / "Robot1_Odometry.dat").write_text("".join(f"{a:.3f} 0.0 {w:.5f}\n" for a, w in zip(t, rate, strict=True)))
    rng = np.random.default_rng(1)
    rows = []
    for frame in np.arange(0.5, 89.0, 0.25):
        yaw = float(np.interp(frame, t, heading))
        for barcode, (x, y) in ((72, (3.0, 0.5)), (27, (2.0, -1.5)), (54, (4.0, 1.5))):
            b = math.remainder(math.atan2(y, x) - yaw, 2 * math.pi)
            if abs(b) < 0.5:
                rows.append(f"{frame + delay_s:.3f} {barcode} {math.hypot(x, y):.3f} {b + rng.normal(0, 0.005):.4f}\n")
    (folder / "Robot1_Measurement.dat").write_text("".join(rows))


def test_the_delay_is_read_off_the_log_and_taken_out(tmp_path: Path) -> None:
    write_wiggle(tmp_path / "ds", 0.2)
    reader = MrclamReader(tmp_path / "ds", robot=1)
    assert reader.sighting_delay_s is None
    first = next(r for r in reader.messages() if isinstance(r, LandmarkSighting))
    assert reader.sighting_delay_s == pytest.approx(0.2, abs=0.02)
    assert first.stamp_s == pytest.approx(0.5 + 0.2 - reader.sighting_delay_s, abs=1e-9)


def test_a_given_delay_is_used_as_is(tmp_path: Path) -> None:
    write_wiggle(tmp_path / "ds", 0.2)
    reader = MrclamReader(tmp_path / "ds", robot=1, sighting_delay_s=0.0)
    first = next(r for r in reader.messages() if isinstance(r, LandmarkSighting))
    assert reader.sighting_delay_s == 0.0 and first.stamp_s == pytest.approx(0.7)
