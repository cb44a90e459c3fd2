"""The merged scan in the scan backends: hector matches part of it and maps all of it (issue 12)."""

from __future__ import annotations

import math

import numpy as np

from app.headless import with_backend
from core import hector
from core.hector import ScanInput
from core.params import SlamParams
from core.records import OdomDelta, Scan, frozen_array
from core.scan_pipeline import hector_step

PARAMS = with_backend(SlamParams(), "hector").with_value("frontend.scan", "merged")


def _room_scan(x_m: float) -> Scan:
    """A 6 x 4 m room seen from (x_m, 0) in all directions."""
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (3.0 - x_m) / c, np.where(c < 0, (-3.0 - x_m) / c, np.inf))
        ty = np.where(s > 0, 2.0 / s, np.where(s < 0, -2.0 / s, np.inf))
    return Scan(0.0, frozen_array(angles), frozen_array(np.minimum(tx, ty)), 0.1, 10.0)


def _half(scan: Scan) -> Scan:
    """Only the beams looking backwards (the part matched)."""
    r = np.where(np.abs(np.asarray(scan.angles_rad)) > math.pi / 2, np.asarray(scan.ranges_m), np.nan)
    return Scan(scan.stamp_s, scan.angles_rad, frozen_array(r), scan.range_min_m, scan.range_max_m)


def test_hector_maps_the_whole_scan_while_matching_part_of_it() -> None:
    start = hector.initial_state(PARAMS.hector, PARAMS.grid)
    first = ScanInput(_room_scan(0.0), OdomDelta(0.0, 0.0, 0.0, 0.0))
    split = hector_step(start, first, PARAMS, _half(first.scan))
    whole = hector.step(start, first, PARAMS.hector, PARAMS.grid)
    assert split.map_updates == whole.map_updates == 1
    np.testing.assert_array_equal(np.asarray(split.maps[0].to_grid().logodds),  # type: ignore[union-attr]
                                  np.asarray(whole.maps[0].to_grid().logodds))  # type: ignore[union-attr]
    # the next scan, 0.5 m on: matched on its backward half, mapped whole (the wall ahead is in the map)
    second = ScanInput(_room_scan(0.5), OdomDelta(0.0, 0.5, 0.0, 0.0))
    moved = hector_step(split, second, PARAMS, _half(second.scan))
    assert moved.map_updates == 2 and moved.last_match is not None and moved.last_match.matched
    assert abs(moved.pose.x_m - 0.5) < 0.05 and abs(moved.pose.y_m) < 0.05
    assert moved.last_match.points < 400  # the backward half only
    only_half = hector.step(split, ScanInput(_half(second.scan), second.odom), PARAMS.hector, PARAMS.grid)
    wall_ahead = moved.maps[0].to_grid()
    assert wall_ahead is not None
    assert np.sum(np.asarray(wall_ahead.logodds) > 1.5) > np.sum(  # two hits on the wall ahead, not one
        np.asarray(only_half.maps[0].to_grid().logodds) > 1.5)  # type: ignore[union-attr]


def test_without_a_match_scan_it_is_hectors_own_step() -> None:
    start = hector.initial_state(PARAMS.hector, PARAMS.grid)
    first = ScanInput(_room_scan(0.0), OdomDelta(0.0, 0.0, 0.0, 0.0))
    mine, its = hector_step(start, first, PARAMS, None), hector.step(start, first, PARAMS.hector, PARAMS.grid)
    assert (mine.pose, mine.map_updates, mine.scans) == (its.pose, its.map_updates, its.scans)
    np.testing.assert_array_equal(np.asarray(mine.maps[0].to_grid().logodds),  # type: ignore[union-attr]
                                  np.asarray(its.maps[0].to_grid().logodds))  # type: ignore[union-attr]
