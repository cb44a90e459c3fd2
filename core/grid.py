"""Log-odds occupancy grid fed from the band pseudo-scan along the SLAM pose.

Every beam with a return marks its end cell occupied and the cells it crossed
free, by sampling the rays at half a cell and counting samples per cell with
one bincount (vectorised over all beams). A NaN beam (blanked people, bad data)
is never integrated; a +inf beam (no return: beyond range or glass) clears free
space only up to `beyond_range_free_m`. Its default is 0 for the Kinect: a
Kinect 0 also means "nearer than 0.8 m", and clearing through a wall the robot
is close to erased that wall in the featureless room. A laser's no-return
really is beyond range, so laser logs can set a limit of a few metres.
Row 0 of `logodds` is the lowest y, as in map_server's origin convention;
the PGM writer flips it so row 0 is at the top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.params import GridParams
from core.records import Pose2D, Scan, frozen_array


@dataclass(frozen=True, slots=True)
class GridMap:
    logodds: NDArray[np.float32]  # (rows, cols), rows along y
    resolution_m: float
    origin_x_m: float  # world position of cell (0, 0)'s lower-left corner
    origin_y_m: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.logodds.shape  # type: ignore[return-value]

    def probability(self) -> NDArray[np.float32]:
        return (1.0 / (1.0 + np.exp(-self.logodds))).astype(np.float32)  # type: ignore[no-any-return]

    def cell_of(self, x_m: NDArray[np.float64],
                y_m: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        col = np.floor((x_m - self.origin_x_m) / self.resolution_m).astype(np.int64)
        row = np.floor((y_m - self.origin_y_m) / self.resolution_m).astype(np.int64)
        return row, col


def empty_grid(params: GridParams, center: Pose2D | None = None) -> GridMap:
    center = center or Pose2D(0.0, 0.0, 0.0)
    cells = int(math.ceil(params.size_m / params.resolution_m))
    half = 0.5 * cells * params.resolution_m
    return GridMap(frozen_array(np.zeros((cells, cells), dtype=np.float32)), params.resolution_m,
                   center.x_m - half, center.y_m - half)


def integrate(grid: GridMap, scan: Scan, pose: Pose2D, params: GridParams) -> GridMap:
    """The grid after one scan taken from `pose` (a new grid; the old one is untouched)."""
    rows, cols = grid.shape
    angles = scan.angles_rad + pose.yaw_rad
    ranges = scan.ranges_m
    hit = np.isfinite(ranges)
    no_return = np.isposinf(ranges)
    res = grid.resolution_m
    free_len = np.where(hit, ranges - 0.5 * res, np.where(no_return, params.beyond_range_free_m, 0.0))
    beams = np.arange(0, ranges.size, params.beam_step)
    free_len_b = free_len[beams]
    max_len = float(free_len_b.max()) if free_len_b.size else 0.0
    counts_free = np.zeros(rows * cols, dtype=np.float32)
    if max_len > 0:
        t = np.arange(0.0, max_len, 0.5 * res)
        inside = t[None, :] < free_len_b[:, None]
        tx = pose.x_m + np.cos(angles[beams])[:, None] * t[None, :]
        ty = pose.y_m + np.sin(angles[beams])[:, None] * t[None, :]
        r, c = grid.cell_of(tx[inside], ty[inside])
        ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        counts_free[r[ok] * cols + c[ok]] = 1.0  # a cell is freed once per scan, however many samples hit it
    hx = pose.x_m + np.cos(angles[hit]) * ranges[hit]
    hy = pose.y_m + np.sin(angles[hit]) * ranges[hit]
    r, c = grid.cell_of(hx, hy)
    ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
    occupied = np.zeros(rows * cols, dtype=bool)
    occupied[r[ok] * cols + c[ok]] = True
    counts_free[occupied] = 0.0  # the end cell of one beam is not freed by its neighbours' rays
    update = counts_free * np.float32(-params.free_logodds)
    update[occupied] += np.float32(params.hit_logodds)
    logodds = np.clip(grid.logodds + update.reshape(rows, cols), -params.clamp_logodds, params.clamp_logodds)
    return GridMap(frozen_array(logodds.astype(np.float32)), grid.resolution_m, grid.origin_x_m, grid.origin_y_m)


def occupied_mask(grid: GridMap, threshold: float = 0.65) -> NDArray[np.bool_]:
    return grid.probability() > threshold  # type: ignore[no-any-return]


def inner_extent_m(grid: GridMap, center_x_m: float, center_y_m: float, band_m: float = 0.5) -> tuple[float, float]:
    """Inner width and height of a room: between the innermost occupied cells through its centre.

    The distance is taken between those cells' centres, the best estimate of
    where each wall surface lies inside its cell. It is measured on every row
    (column) within `band_m` of the centre and reported as the median, so one
    stray cell does not decide it.
    """
    occ = occupied_mask(grid)
    res = grid.resolution_m
    rows, cols = grid.cell_of(np.array([center_x_m]), np.array([center_y_m]))
    r0, c0 = int(rows[0]), int(cols[0])
    half = max(1, int(band_m / res))

    def spans(lines: NDArray[np.bool_], centre: int) -> list[float]:
        out = []
        for line in lines:
            left = np.flatnonzero(line[:centre])
            right = np.flatnonzero(line[centre:])
            if left.size and right.size:
                out.append((centre + right[0] - left[-1]) * res)
        return out

    widths = spans(occ[max(0, r0 - half): r0 + half + 1, :], c0)
    heights = spans(occ[:, max(0, c0 - half): c0 + half + 1].T, r0)
    return (float(np.median(widths)) if widths else math.nan, float(np.median(heights)) if heights else math.nan)
