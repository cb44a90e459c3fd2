"""Seed 000's spike cases on synthetic slices: bridged bad data, Fig. 4, a steep wall."""

from __future__ import annotations

import math

import numpy as np

from core.depth import SlicePoints
from core.params import SpikeParams
from core.spikes import spikes

N = 640
HFOV = math.radians(57.0)
BEARINGS = np.linspace(HFOV / 2, -HFOV / 2, N)  # column 0 looks left


def cast(surfaces) -> np.ndarray:
    """Range per column from a list of functions bearing -> range (nearest wins)."""
    r = np.full(N, np.inf)
    for f in surfaces:
        r = np.minimum(r, f(BEARINGS))
    return r


def wall(distance_m: float, angle_rad: float = 0.0):
    """A straight wall whose normal makes `angle_rad` with the optical axis."""
    def f(b):
        c = np.cos(b - angle_rad)
        return np.where(c > 1e-3, distance_m / c, np.inf)
    return f


def post(x_m: float, y_m: float, radius_m: float):
    """A thin vertical cylinder (a chair leg)."""
    def f(b):
        d = np.array([np.cos(b), np.sin(b)])
        proj = d[0] * x_m + d[1] * y_m
        perp2 = x_m * x_m + y_m * y_m - proj * proj
        inside = perp2 <= radius_m**2
        return np.where(inside, proj - np.sqrt(np.maximum(radius_m**2 - perp2, 0.0)), np.inf)
    return f


def as_slice(ranges: np.ndarray, bad: np.ndarray | None = None) -> SlicePoints:
    ranges = ranges.copy()
    bad = np.zeros(N, dtype=bool) if bad is None else bad
    ranges[bad | ~np.isfinite(ranges)] = np.nan
    return SlicePoints(0.0, 240, ranges * np.cos(BEARINGS), ranges * np.sin(BEARINGS), np.zeros(N, bool), bad)


def test_leg_in_front_of_wall_is_one_spike_on_the_leg() -> None:
    found = spikes(as_slice(cast([wall(3.0), post(2.0, 0.1, 0.012)])), SpikeParams())
    assert len(found.x_m) == 1
    assert math.hypot(found.x_m[0] - 2.0, found.y_m[0] - 0.1) < 0.02


def test_bad_data_around_the_spike_is_bridged() -> None:
    """The Kinect loses the leg's edges and part of the wall: neighbours are found across the gap."""
    ranges = cast([wall(3.0), post(2.0, 0.1, 0.012)])
    leg = np.flatnonzero(ranges < 2.5)
    bad = np.zeros(N, dtype=bool)
    bad[leg[0] - 25: leg[0]] = True  # glancing edge and wall on the left
    bad[leg[-1] + 1: leg[-1] + 30] = True
    bad[leg[0]] = bad[leg[-1]] = True
    found = spikes(as_slice(ranges, bad), SpikeParams())
    assert len(found.x_m) == 1
    assert math.hypot(found.x_m[0] - 2.0, found.y_m[0] - 0.1) < 0.02


def test_protruding_side_only_fig4() -> None:
    """A box in front of a wall: its front corner is a spike; the wall pixels beside it are not."""
    box_corner = (2.0, 0.0)

    def box(b):  # two faces meeting at the corner, at 45 degrees to the line of sight
        out = np.full(b.shape, np.inf)
        for sign in (1.0, -1.0):
            # face from the corner going back at 45 degrees to the side `sign`
            d = np.array([np.cos(b), np.sin(b)])
            e = np.array([math.cos(math.pi / 4), sign * math.sin(math.pi / 4)])
            denom = d[0] * e[1] - d[1] * e[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (box_corner[0] * e[1] - box_corner[1] * e[0]) / denom
                s = (box_corner[0] * d[1] - box_corner[1] * d[0]) / denom
            ok = (s >= 0) & (s <= 0.3) & (t > 0)
            out = np.where(ok, np.minimum(out, t), out)
        return out

    found = spikes(as_slice(cast([wall(3.5), box])), SpikeParams())
    assert len(found.x_m) == 1
    assert math.hypot(found.x_m[0] - box_corner[0], found.y_m[0] - box_corner[1]) < 0.02
    # The wall behind the box is never reported, wherever the box's silhouette falls on it.
    assert np.all(found.x_m < 3.0)


def test_steep_wall_is_no_spike() -> None:
    for angle_deg in (0.0, 40.0, 70.0, 80.0):
        slice_ = as_slice(cast([wall(2.0, math.radians(angle_deg))]))
        assert len(spikes(slice_, SpikeParams()).x_m) == 0, angle_deg


def test_threshold_separates_corner_from_leg() -> None:
    """A right-angle corner turns by pi/2; a leg against a far wall by almost pi."""
    leg_scene = as_slice(cast([wall(3.0), post(2.0, 0.1, 0.012)]))
    assert len(spikes(leg_scene, SpikeParams(slope_diff_rad=2.5)).x_m) == 1
    assert len(spikes(leg_scene, SpikeParams(slope_diff_rad=3.1)).x_m) == 0
    rejected = spikes(leg_scene, SpikeParams(slope_diff_rad=3.1))
    assert np.min(np.hypot(rejected.rejected_x_m - 2.0, rejected.rejected_y_m - 0.1)) < 0.02


def test_too_few_points_give_nothing() -> None:
    empty = as_slice(np.full(N, np.nan))
    assert len(spikes(empty, SpikeParams()).x_m) == 0
