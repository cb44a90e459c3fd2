"""Maps of the graph backend rebuilt from keyframes: the tracker's levels and loop-closure submaps.

After an optimisation every keyframe scan is integrated again at its corrected pose. Doing
that through `TiledGrid.patch` / `with_patch` per scan would copy tiles in and out hundreds of
times, so a rebuild integrates all scans into one dense array per level (aligned to the tile
grid) with `core.grid.integrate` on a window around each scan, and chops it into tiles once.
The result is cell for cell what `core.hector.integrate_tiled` would give, scan after scan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from core import grid
from core.grid import GridMap
from core.params import GridParams
from core.records import Pose2D, Scan, frozen_array
from core.scan_match import ProbabilityMap
from core.tiled_grid import TiledGrid

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Keyframe:
    """A scan the graph keeps: its endpoints in the robot frame (for matching) and the scan (for maps)."""

    index: int
    stamp_s: float
    scan: Scan  # clipped to the usable range
    mount: Pose2D  # the sensor in the robot frame
    points: FloatArray  # (N, 2) endpoints in the robot frame, read-only
    reach_m: float  # the farthest finite return used
    travel_m: float  # path length driven from the first keyframe to this one


def clip_scan(scan: Scan, max_range_m: float) -> Scan:
    """Returns beyond the usable range become no return (+inf), as core.hector does for its maps."""
    r = np.asarray(scan.ranges_m)
    with np.errstate(invalid="ignore"):
        far = r > max_range_m
    if not math.isfinite(max_range_m) or not far.any():
        return scan
    return Scan(scan.stamp_s, scan.angles_rad, frozen_array(np.where(far, np.inf, r)), scan.range_min_m,
                min(scan.range_max_m, max_range_m))


def finite_reach(scan: Scan) -> float:
    r = np.asarray(scan.ranges_m)
    finite = r[np.isfinite(r)]
    return float(finite.max()) if finite.size else 1.0


def sensor_pose(pose: FloatArray | Pose2D, mount: Pose2D) -> Pose2D:
    p = pose if isinstance(pose, Pose2D) else Pose2D(float(pose[0]), float(pose[1]), float(pose[2]))
    return p.compose(mount)


def dense_integrate(keyframes: Sequence[Keyframe], poses: FloatArray, resolution_m: float,
                    grid_params: GridParams, tile_cells: int = 64) -> GridMap | None:
    """All keyframe scans at their poses (rows of `poses`) in one dense grid aligned to tiles."""
    if not keyframes:
        return None
    sensors = [sensor_pose(p, k.mount) for k, p in zip(keyframes, poses, strict=True)]
    reach = np.array([k.reach_m for k in keyframes]) + 2 * resolution_m
    xs, ys = np.array([s.x_m for s in sensors]), np.array([s.y_m for s in sensors])
    tile_m = tile_cells * resolution_m
    c0, r0 = math.floor(float((xs - reach).min()) / tile_m), math.floor(float((ys - reach).min()) / tile_m)
    c1, r1 = math.floor(float((xs + reach).max()) / tile_m) + 1, math.floor(float((ys + reach).max()) / tile_m) + 1
    dense = np.zeros(((r1 - r0) * tile_cells, (c1 - c0) * tile_cells), dtype=np.float32)
    ox, oy = c0 * tile_m, r0 * tile_m
    level = replace(grid_params, resolution_m=resolution_m)
    for kf, s, rch in zip(keyframes, sensors, reach, strict=True):
        ca, cb = int((s.x_m - rch - ox) / resolution_m), int(math.ceil((s.x_m + rch - ox) / resolution_m))
        ra, rb = int((s.y_m - rch - oy) / resolution_m), int(math.ceil((s.y_m + rch - oy) / resolution_m))
        ca, ra = max(ca, 0), max(ra, 0)
        window = GridMap(dense[ra:rb, ca:cb], resolution_m, ox + ca * resolution_m, oy + ra * resolution_m)
        dense[ra:rb, ca:cb] = grid.integrate(window, kf.scan, s, level).logodds
    return GridMap(frozen_array(dense), resolution_m, ox, oy)


def rebuild_levels(keyframes: Sequence[Keyframe], poses: FloatArray, levels: int,
                   grid_params: GridParams) -> tuple[TiledGrid, ...]:
    """Fresh tiled maps (finest first, as core.hector keeps them) from every keyframe at its pose."""
    out = []
    for k in range(levels):
        res = grid_params.resolution_m * 2**k
        empty = TiledGrid(res)
        dense = dense_integrate(keyframes, poses, res, grid_params, empty.tile_cells)
        out.append(empty if dense is None else empty.with_patch(dense))
    return tuple(out)


def submap_levels(keyframes: Sequence[Keyframe], poses: FloatArray, levels: int,
                  grid_params: GridParams) -> tuple[ProbabilityMap, ...]:
    """A matching map (coarse first) from a few keyframes: the fine grid, then max-pooled levels.

    Max-pooling keeps a wall cell a wall at the coarse levels, so their wide basin still points
    at the walls (as core.rbpf's local maps do).
    """
    dense = dense_integrate(keyframes, poses, grid_params.resolution_m, grid_params, tile_cells=8)
    if dense is None:
        return ()
    out = [ProbabilityMap.of(dense)]
    for _ in range(levels - 1):
        out.append(pool(out[-1]))
    return tuple(reversed(out))


def pool(pmap: ProbabilityMap) -> ProbabilityMap:
    """Half the resolution, each cell the largest of the four it covers."""
    v = pmap.values
    rows, cols = (v.shape[0] // 2) * 2, (v.shape[1] // 2) * 2
    pooled = v[:rows, :cols].reshape(rows // 2, 2, cols // 2, 2).max(axis=(1, 3))
    return ProbabilityMap(pooled, 2 * pmap.resolution_m, pmap.origin_x_m, pmap.origin_y_m)
