"""Kinect-like crops: field of view and REP 117 range window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.records import Scan
from drivers.logs.crop import crop_scan, parse_range


def scan() -> Scan:
    angles = np.radians(np.arange(-90.0, 90.5, 1.0))
    ranges = np.full(angles.size, 3.0)
    ranges[90] = 0.3  # straight ahead, too close
    ranges[91] = 9.0  # beyond the window
    ranges[92] = np.nan
    return Scan(1.0, angles, ranges, 0.0, 80.0)


def test_fov_keeps_beams_within_half_the_angle() -> None:
    cropped = crop_scan(scan(), fov_deg=57.0)
    assert np.all(np.abs(cropped.angles_rad) <= math.radians(28.5) + 1e-9)
    assert cropped.angles_rad.size == 57  # -28 .. +28 deg at 1 deg


def test_range_window_marks_rep117() -> None:
    cropped = crop_scan(scan(), range_m=(0.6, 6.0))
    assert np.isneginf(cropped.ranges_m[90]) and np.isposinf(cropped.ranges_m[91]) and np.isnan(cropped.ranges_m[92])
    assert (cropped.range_min_m, cropped.range_max_m) == (0.6, 6.0)
    assert cropped.ranges_m[0] == 3.0


@pytest.mark.parametrize("text", ["6", "6:0.6", "a:b", "-1:2", "0:inf"])
def test_bad_range_is_an_error(text: str) -> None:
    with pytest.raises(ValueError, match="--range-m"):
        parse_range(text)
