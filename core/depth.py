"""Depth processing: blanking masks, depth to metric points, the slice and the band pseudo-scan.

The camera optical frame (z forward, x right, y down) is converted to the
robot frame (x forward, y left, z up) here and nowhere else. The camera looks
horizontally from `DepthParams.camera_height_m` above the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.params import DepthParams
from core.records import DepthFrame, Intrinsics, Scan, frozen_array


@dataclass(frozen=True, slots=True)
class Blanked:
    """A depth image with its masks. Bad data is marked, not deleted (seed 000).

    Metric depth is made on demand, for the rows a stage needs (the slice needs
    one, the band scan every other one): converting all 300k pixels every frame
    cost more than the spike detector.
    """

    stamp_s: float
    depth_mm: NDArray[np.uint16]
    human: NDArray[np.bool_]
    bad: NDArray[np.bool_]

    def rows_m(self, rows: slice | int) -> NDArray[np.float32]:
        """Depth in metres of some rows, NaN where a person or bad data was blanked."""
        out = self.depth_mm[rows].astype(np.float32) * np.float32(0.001)
        out[self.human[rows] | self.bad[rows]] = np.nan
        return out

    @property
    def depth_m(self) -> NDArray[np.float32]:
        """The whole image in metres, NaN where blanked."""
        return self.rows_m(slice(None))


@dataclass(frozen=True, slots=True)
class SlicePoints:
    """One image row as points in the robot frame; NaN where the pixel was blanked."""

    stamp_s: float
    row: int
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    human: NDArray[np.bool_]
    bad: NDArray[np.bool_]


def blank(frame: DepthFrame) -> Blanked:
    """Human mask from the player index, bad-data mask from zero (no reading) pixels."""
    depth_mm = frame.depth_mm
    bad = depth_mm == 0
    human = frame.player_index > 0 if frame.player_index is not None else np.zeros_like(bad)
    human &= ~bad
    return Blanked(frame.stamp_s, frozen_array(depth_mm), frozen_array(human), frozen_array(bad))


def column_lateral(k: Intrinsics) -> NDArray[np.float64]:
    """Robot-frame y per metre of depth for each image column (image x right = robot y negative)."""
    return -(np.arange(k.width_px, dtype=float) - k.cx_px) / k.fx_px


def to_points(blanked: Blanked, k: Intrinsics, params: DepthParams) -> NDArray[np.float32]:
    """All pixels as robot-frame points (h, w, 3): x forward, y left, z up from the floor."""
    z = blanked.depth_m
    lateral = column_lateral(k).astype(np.float32)
    down = ((np.arange(k.height_px, dtype=np.float32) - np.float32(k.cy_px)) / np.float32(k.fy_px))
    x = z
    y = z * lateral[None, :]
    height = np.float32(params.camera_height_m) - z * down[:, None]
    return np.stack([x, y, height], axis=-1)


def slice_row(blanked: Blanked, k: Intrinsics, params: DepthParams) -> SlicePoints:
    """The horizontal slice of seed 000: one image row as points in the robot frame."""
    row = min(max(params.slice_row, 0), k.height_px - 1)
    z = blanked.rows_m(row).astype(float)
    return SlicePoints(
        blanked.stamp_s, row, frozen_array(z), frozen_array(z * column_lateral(k)),
        frozen_array(blanked.human[row]), frozen_array(blanked.bad[row]),
    )


def nearest_surface(z: NDArray[np.float32], spread_mm_per_m2: float) -> NDArray[np.float32]:
    """Per column, the depth of the nearest surface: the mean of the samples within spread x z^2 of the nearest.

    `z` holds +inf where a pixel is not in the band (NaN never counts). The nearest sample alone is
    biased short by the noise and the disparity steps (`DepthParams.band_surface_mm_per_m2` says by how
    much); the samples that the spread puts on the same surface average that out. Columns with nothing
    in the band stay +inf.
    """
    nearest = np.min(z, axis=0)
    if spread_mm_per_m2 <= 0.0:
        return nearest
    finite = np.isfinite(nearest)
    limit = np.where(finite, nearest + np.float32(spread_mm_per_m2 * 1e-3) * nearest * nearest, -np.inf)
    same = z <= limit[None, :]
    count = same.sum(axis=0)
    total = np.where(same, z, np.float32(0.0)).sum(axis=0, dtype=np.float64)
    return np.where(count > 0, total / np.maximum(count, 1), nearest).astype(np.float32)


def band_scan(blanked: Blanked, k: Intrinsics, params: DepthParams, range_min_m: float = 0.8,
              range_max_m: float = 4.0) -> Scan:
    """The pseudo-scan of seed 001 Eq. 7-9: per column, the nearest point between floor and ceiling.

    Several rows aggregated this way (seed 000's "several slices") let low
    obstacles such as a 0.19 m box reach the grid. Per REP 117 a column is
    NaN when people were blanked in it (unknown), +inf when it has no return
    at all in the band (beyond range, glass), else the range in metres.
    Every `band_row_step`-th row is used: a low box still covers many rows.
    """
    rows = slice(0, k.height_px, params.band_row_step)
    z = blanked.rows_m(rows)
    down = (np.arange(k.height_px, dtype=np.float32)[rows] - np.float32(k.cy_px)) / np.float32(k.fy_px)
    height = np.float32(params.camera_height_m) - z * down[:, None]
    in_band = (height >= params.band_floor_m) & (height <= params.band_ceiling_m)
    nearest = nearest_surface(np.where(in_band, z, np.inf), params.band_surface_mm_per_m2)
    lateral = column_lateral(k)
    ranges = nearest * np.sqrt(1.0 + lateral * lateral)
    people = blanked.human[rows].any(axis=0)
    ranges = np.where(np.isfinite(ranges), ranges, np.where(people, np.nan, np.inf))
    angles = np.arctan(lateral)
    return Scan(blanked.stamp_s, frozen_array(angles), frozen_array(ranges), range_min_m, range_max_m)
