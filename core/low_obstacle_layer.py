"""The low-obstacle layer of a merged-scan map (issue 12, seed 004's "merged maps the 0.19 m box").

The laser sits 0.30 m above the floor, the Kinect's band pseudo-scan reaches down to
`depth.band_floor_m`. In one log-odds grid fed with the merged scan, a box lower than the
laser is seen by the Kinect's 57 degrees now and then, while the laser's 270 degrees of rays
pass over it, from behind and the sides, and clear its cells far more often: the box never
shows. So the map a backend reports keeps two layers:

- the main layer: the backend's own map of the merged scan, which scan matching reads
  (laser rays update only this one);
- this layer: a separate log-odds map that only the Kinect pseudo-scan's beams update, with
  their hits and their free space, at the backend's pose, once the robot has moved
  `grid.low_layer_update_distance_m` or turned `grid.low_layer_update_angle_rad` since the
  layer's last update (a standing robot does not pile up its own noise; the backends' own map
  updates, 1 m apart for rbpf, would see a low box too seldom).

The reported grid (`combined`) is the cell-wise maximum occupancy of the two wherever this
layer holds a cell occupied (log-odds above 0): a cell either sensor holds occupied is occupied.
Where this layer holds a cell free, the main layer's value stands: a plain maximum would there
take the less certain of two "free"s, and the laser's free space, swept a hundred times, would
turn grey wherever the Kinect looked once. A cell the main layer never observed (log-odds
exactly 0) takes this layer's value, so the Kinect's free space shows where the laser never
looked. Core only: pure functions on immutable records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.grid import GridMap
from core.hector import integrate_tiled
from core.params import GridParams
from core.records import Pose2D, Scan, frozen_array, wrap_angle
from core.tiled_grid import TiledGrid


@dataclass(frozen=True, slots=True)
class LowObstacleLayer:
    """The Kinect-only layer: a tiled log-odds map at the grid resolution and how often it was updated."""

    grid: TiledGrid
    updates: int = 0
    last_pose: Pose2D | None = None  # the robot's pose at the last update

    def to_grid(self) -> GridMap | None:
        return self.grid.to_grid()


def empty_layer(grid_params: GridParams) -> LowObstacleLayer:
    return LowObstacleLayer(TiledGrid(grid_params.resolution_m))


def needs_update(layer: LowObstacleLayer, robot_pose: Pose2D, grid_params: GridParams) -> bool:
    last = layer.last_pose
    if last is None:
        return True
    moved = math.hypot(robot_pose.x_m - last.x_m, robot_pose.y_m - last.y_m)
    turned = abs(wrap_angle(robot_pose.yaw_rad - last.yaw_rad))
    return moved >= grid_params.low_layer_update_distance_m or turned >= grid_params.low_layer_update_angle_rad


def integrate_kinect(layer: LowObstacleLayer, kinect: Scan, robot_pose: Pose2D, kinect_mount: Pose2D,
                     grid_params: GridParams, max_range_m: float) -> LowObstacleLayer:
    """The layer after one Kinect pseudo-scan taken from `robot_pose` (hits and free space, as every grid)."""
    tiled = integrate_tiled(layer.grid, kinect, robot_pose.compose(kinect_mount), grid_params, max_range_m)
    return LowObstacleLayer(tiled, layer.updates + 1, robot_pose)


def update(layer: LowObstacleLayer | None, kinect: Scan, robot_pose: Pose2D, kinect_mount: Pose2D,
           grid_params: GridParams, max_range_m: float) -> LowObstacleLayer:
    """The layer (a new one for None) with the scan integrated if the robot moved or turned enough since."""
    current = layer if layer is not None else empty_layer(grid_params)
    if not needs_update(current, robot_pose, grid_params):
        return current
    return integrate_kinect(current, kinect, robot_pose, kinect_mount, grid_params, max_range_m)


def combined(main: GridMap | None, low: GridMap | None) -> GridMap | None:
    """Two grids of one resolution in one: the maximum where `low` holds a cell occupied, else `main`'s value.

    A cell `main` never observed (log-odds 0) takes `low`'s value, free or occupied.

    The result covers both grids' extents. Grids of different resolutions cannot be combined
    cell for cell: that is a ValueError.
    """
    if low is None:
        return main
    if main is None:
        return low
    res = main.resolution_m
    if not math.isclose(res, low.resolution_m, rel_tol=1e-9):
        raise ValueError(f"cannot combine grids of {res} m and {low.resolution_m} m cells")
    (mr, mc), (lr, lc) = _cell_origin(main), _cell_origin(low)
    r0, c0 = min(mr, lr), min(mc, lc)
    r1 = max(mr + main.shape[0], lr + low.shape[0])
    c1 = max(mc + main.shape[1], lc + low.shape[1])
    out = np.zeros((r1 - r0, c1 - c0), dtype=np.float32)
    out[mr - r0:mr - r0 + main.shape[0], mc - c0:mc - c0 + main.shape[1]] = main.logodds
    target = out[lr - r0:lr - r0 + low.shape[0], lc - c0:lc - c0 + low.shape[1]]
    values = np.asarray(low.logodds, dtype=np.float32)
    take = ((values > 0.0) & (values > target)) | ((target == 0.0) & (values != 0.0))
    target[take] = values[take]
    return GridMap(frozen_array(out), res, main.origin_x_m + (c0 - mc) * res, main.origin_y_m + (r0 - mr) * res)


def _cell_origin(g: GridMap) -> tuple[int, int]:
    """The grid's (row, column) of cell (0, 0) on the common lattice of cells `resolution_m` wide."""
    return round(g.origin_y_m / g.resolution_m), round(g.origin_x_m / g.resolution_m)
