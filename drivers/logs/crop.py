"""Kinect-like crops of a laser scan: what a Kinect on the same robot would have seen.

`--fov-deg 57` keeps the beams within half that angle of the laser's front;
`--range-m 0.6:6` marks readings outside the window as REP 117 says: closer
than the minimum -inf, beyond the maximum (or no return) +inf. NaN
(erroneous) readings stay NaN.
"""

from __future__ import annotations

import math

import numpy as np

from core.records import Scan, frozen_array


def parse_range(text: str) -> tuple[float, float]:
    """`A:B` in metres, 0 <= A < B."""
    lo_text, sep, hi_text = text.partition(":")
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise ValueError(f"--range-m: expected MIN:MAX in metres, got {text!r}") from None
    if not sep or not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise ValueError(f"--range-m: expected 0 <= MIN < MAX, got {text!r}")
    return lo, hi


def check_fov(fov_deg: float) -> float:
    if not math.isfinite(fov_deg) or not 0 < fov_deg <= 360:
        raise ValueError(f"--fov-deg: expected an angle in (0, 360], got {fov_deg}")
    return fov_deg


def crop_scan(scan: Scan, fov_deg: float | None = None, range_m: tuple[float, float] | None = None) -> Scan:
    """The scan restricted to a field of view around the front and a range window."""
    angles, ranges = np.asarray(scan.angles_rad), np.asarray(scan.ranges_m)
    range_min, range_max = scan.range_min_m, scan.range_max_m
    if fov_deg is not None:
        # A small tolerance so that a beam exactly on the edge is kept despite rounding.
        keep = np.abs(angles) <= math.radians(fov_deg) / 2.0 + 1e-9
        angles, ranges = angles[keep], ranges[keep]
    if range_m is not None:
        lo, hi = range_m
        ranges = ranges.copy()
        with np.errstate(invalid="ignore"):
            ranges[ranges < lo] = -np.inf
            ranges[ranges > hi] = np.inf
        range_min, range_max = max(lo, range_min), min(hi, range_max)
    return Scan(scan.stamp_s, frozen_array(angles), frozen_array(ranges), range_min, range_max)
