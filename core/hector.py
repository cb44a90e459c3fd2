"""Hector-style SLAM: every scan matched to a multi-resolution occupancy map (Kohlbrecher et al. 2011).

Each scan is matched coarse to fine (core.scan_match) against the map built
so far; the map is updated with the matched pose only when the robot has
moved `map_update_distance_m` or turned `map_update_angle_rad` since the
last update (seed 001's thresholds), so a standing robot does not smear its
map with its own noise.

Odometry. Hector SLAM itself ignores the wheels: it starts each match at the
previous pose. We let the wheel odometry seed the guess and add it as a
prior by default (`use_odometry`), because the Kinect's 57-degree view is
exactly where scan matching alone fails: a corridor seen end-on, or a
featureless wall, leaves one direction unconstrained (seeds 001 and 004),
and a 30 Hz robot turning at 1 rad/s moves 2 degrees between frames, which
a narrow scan's basin can miss. Where the scan constrains the pose the
prior is far weaker than the scan and changes nothing. `use_odometry = off`
gives the original behaviour for laser logs and for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from core import grid
from core.grid import GridMap
from core.params import GridParams, HectorParams
from core.records import OdomDelta, Pose2D, Scan, wrap_angle
from core.scan_match import MatchOptions, MatchResult, PosePrior, ProbabilityMap, match, scan_points
from core.tiled_grid import TiledGrid


@dataclass(frozen=True, slots=True)
class MatchWindow:
    """The probability maps the matcher reads, cut around where the robot is (refreshed on map change)."""

    levels: tuple[ProbabilityMap, ...]  # coarse to fine
    center_x_m: float
    center_y_m: float


@dataclass(frozen=True, slots=True)
class HectorState:
    pose: Pose2D = Pose2D(0.0, 0.0, 0.0)
    maps: tuple[TiledGrid, ...] = ()  # finest first
    last_update_pose: Pose2D | None = None
    window: MatchWindow | None = None
    map_updates: int = 0
    scans: int = 0
    last_match: MatchResult | None = None

    def finest(self) -> GridMap | None:
        return self.maps[0].to_grid() if self.maps else None


@dataclass(frozen=True, slots=True)
class ScanInput:
    """One scan for a scan-matching backend, with the odometry since the previous one."""

    scan: Scan
    odom: OdomDelta
    mount: Pose2D = field(default=Pose2D(0.0, 0.0, 0.0))  # the sensor in the robot frame


def initial_state(params: HectorParams, grid_params: GridParams) -> HectorState:
    maps = tuple(TiledGrid(grid_params.resolution_m * 2**k) for k in range(params.levels))
    return HectorState(maps=maps)


def odometry_prior(guess: Pose2D, odom: OdomDelta, params: HectorParams) -> PosePrior:
    """The wheels' belief about the new pose: noise grows with the distance and the turn since the last scan."""
    dist = math.hypot(odom.dx_m, odom.dy_m)
    sigma_xy = (params.odom_sigma_xy_m + params.odom_sigma_per_m * dist
                + params.odom_sigma_xy_per_rad * abs(odom.dyaw_rad))
    sigma_yaw = params.odom_sigma_yaw_rad + params.odom_sigma_per_rad * abs(odom.dyaw_rad)
    return PosePrior(guess, np.diag([sigma_xy**-2, sigma_xy**-2, sigma_yaw**-2]))


def match_options(params: HectorParams) -> MatchOptions:
    return MatchOptions(iterations=params.iterations, residual_sigma=params.residual_sigma)


def sensor_points(inputs: ScanInput, max_range_m: float, step: int = 1) -> NDArray[np.float64]:
    """The scan's endpoints in the robot frame (through the sensor's mount), every `step`-th beam."""
    scan = inputs.scan
    if step > 1:
        scan = Scan(scan.stamp_s, scan.angles_rad[::step], scan.ranges_m[::step], scan.range_min_m, scan.range_max_m)
    pts = scan_points(scan, max_range_m)
    m = inputs.mount
    c, s = math.cos(m.yaw_rad), math.sin(m.yaw_rad)
    return np.column_stack((m.x_m + c * pts[:, 0] - s * pts[:, 1], m.y_m + s * pts[:, 0] + c * pts[:, 1]))


def step(state: HectorState, inputs: ScanInput, params: HectorParams,
         grid_params: GridParams) -> HectorState:
    """Match one scan, then update the map if the robot moved enough since the last update."""
    if not state.maps:
        state = initial_state(params, grid_params)
    points = sensor_points(inputs, match_range_m(inputs.scan, params))
    use_odom = params.use_odometry == "on"
    guess = state.pose.compose(inputs.odom.as_pose()) if use_odom else state.pose
    prior = odometry_prior(guess, inputs.odom, params) if use_odom else None
    window = state.window
    if state.last_update_pose is None or window is None:
        result = MatchResult(guess, np.zeros((3, 3)), np.zeros((3, 3)), 0.0, 0.0, 0, points.shape[0], 1.0, False)
    else:
        if math.hypot(guess.x_m - window.center_x_m, guess.y_m - window.center_y_m) > params.window_refresh_m:
            window = cut_window(state.maps, guess, min(_finite_reach(inputs.scan), params.max_range_m), params)
        result = match(window.levels, points, guess, match_options(params), prior)
    pose = result.pose
    state = replace(state, pose=pose, scans=state.scans + 1, last_match=result, window=window)
    if needs_map_update(state.last_update_pose, pose, params, field_of_view_rad(inputs.scan)):
        state = update_maps(state, inputs, pose, params, grid_params)
    return state


def needs_map_update(last: Pose2D | None, pose: Pose2D, params: HectorParams, fov_rad: float = 2 * math.pi) -> bool:
    """Hector's thresholds; the angle one is capped at a fraction of the scan's field of view.

    With a 57-degree Kinect view, Hector's 0.9 rad would let the robot turn
    past everything it has mapped before the next update, leaving the scan
    nothing to match but odometry; a laser's 180-270 degrees never hits the cap.
    """
    if last is None:
        return True
    moved = math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m)
    turned = abs(wrap_angle(pose.yaw_rad - last.yaw_rad))
    angle = min(params.map_update_angle_rad, params.map_update_fov_fraction * fov_rad)
    return moved >= params.map_update_distance_m or turned >= angle


def field_of_view_rad(scan: Scan) -> float:
    a = np.asarray(scan.angles_rad)
    return float(a.max() - a.min()) if a.size > 1 else 2 * math.pi


def match_range_m(scan: Scan, params: HectorParams) -> float:
    """Returns farther than the map reaches, less a margin, are not matched.

    The map ends where the last update's scan ended. A new scan taken 0.3 m
    further down a corridor sees its side walls 0.3 m beyond that frontier,
    and the frontier's gradient pulls those endpoints, and the pose, back:
    a small bias per scan that adds up along a corridor, where nothing else
    fixes the position. Matching only what the map already reaches removes it.
    """
    reach = min(params.max_range_m, scan.range_max_m)
    return max(reach - params.match_range_margin_m, 0.5 * reach)


def update_maps(state: HectorState, inputs: ScanInput, pose: Pose2D, params: HectorParams,
                grid_params: GridParams) -> HectorState:
    sensor_pose = pose.compose(inputs.mount)
    maps = tuple(integrate_tiled(m, inputs.scan, sensor_pose, grid_params, params.max_range_m) for m in state.maps)
    return replace(state, maps=maps, last_update_pose=pose, map_updates=state.map_updates + 1,
                   window=cut_window(maps, pose, min(_finite_reach(inputs.scan), params.max_range_m), params))


def integrate_tiled(tiled: TiledGrid, scan: Scan, sensor_pose: Pose2D, grid_params: GridParams,
                    max_range_m: float) -> TiledGrid:
    """One scan into a tiled map: a dense patch around the rays, ray cast, written back."""
    reach = min(_finite_reach(scan), max_range_m) + 2 * tiled.resolution_m
    patch = tiled.patch(sensor_pose.x_m - reach, sensor_pose.y_m - reach,
                        sensor_pose.x_m + reach, sensor_pose.y_m + reach)
    level = replace(grid_params, resolution_m=tiled.resolution_m)
    return tiled.with_patch(grid.integrate(patch, _clip_scan(scan, max_range_m), sensor_pose, level))


def _finite_reach(scan: Scan) -> float:
    r = np.asarray(scan.ranges_m)
    finite = r[np.isfinite(r)]
    return float(finite.max()) if finite.size else 1.0


def _clip_scan(scan: Scan, max_range_m: float) -> Scan:
    """Returns beyond the usable range are treated as no return (+inf), as GMapping's maxUrange does."""
    if not math.isfinite(max_range_m):
        return scan
    r = np.asarray(scan.ranges_m)
    with np.errstate(invalid="ignore"):
        far = r > max_range_m
    if not far.any():
        return scan
    clipped = np.where(far, np.inf, r)
    clipped.flags.writeable = False
    return Scan(scan.stamp_s, scan.angles_rad, clipped, scan.range_min_m, min(scan.range_max_m, max_range_m))


def cut_window(maps: tuple[TiledGrid, ...], pose: Pose2D, scan_reach_m: float, params: HectorParams) -> MatchWindow:
    """Probability maps around `pose`, wide enough for the scan's reach until the next refresh."""
    reach = scan_reach_m + params.window_refresh_m + 0.5
    levels = tuple(
        ProbabilityMap.of(m.patch(pose.x_m - reach, pose.y_m - reach, pose.x_m + reach, pose.y_m + reach))
        for m in reversed(maps)
    )
    return MatchWindow(levels, pose.x_m, pose.y_m)
