"""Seed 004's merged scan: the Kinect pseudo-scan and a laser scan on one polar grid in the robot frame.

The method (seed 004, section III), with the mounting offsets the seed lacked:
1. Each scan's endpoints go from its sensor frame to the robot frame through the
   sensor's mount (x, y, yaw); the seed required both centres to coincide.
2. Endpoints are binned by robot-frame bearing on the laser's angular grid: bins of
   `bin_rad` over the full circle (0.352 deg: the URG's 360/1024, so 1024 bins as in
   the seed). When a laser scan is given and its beam spacing is within 2 % of
   `bin_rad`, the grid takes the laser's exact spacing, so every laser beam has a bin.
3. Where several endpoints fall in one bin the nearest wins ("safer to assume the
   existence of nearer obstacle").
4. Bins without an endpoint: with blind_fill="rep117" (the default) they carry the
   sensor's own REP 117 reading when a beam looked that way (+inf nothing within range,
   -inf too near, NaN invalid; -inf beats a finite endpoint, being nearer still) and NaN
   in the blind spot no sensor sees (unknown, not free). With blind_fill="seed" every
   bin without an endpoint reads the seed's 10 m, beyond range_max, which SLAM filters.

`source` names the sensor of each bin's endpoint: 0 none, 1 Kinect, 2 laser.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.params import LaserParams
from core.records import FloatArray, Pose2D, Scan, frozen_array

SOURCE_NONE = 0
SOURCE_KINECT = 1
SOURCE_LASER = 2
SEED_BLIND_RANGE_M = 10.0
BLIND_FILLS = ("rep117", "seed")
_SNAP_TOLERANCE = 0.02
# Sort keys of the readings that are not endpoints: -inf first (nearest), then endpoints, +inf, NaN.
_KEY_NEAR = -1.0
_KEY_FAR = 1e12
_KEY_INVALID = 2e12
CENTRED = Pose2D(0.0, 0.0, 0.0)
FACING_BACK = Pose2D(0.0, 0.0, math.pi)  # seed 004's laser: at the centre, facing backwards
DEFAULT_BIN_RAD = math.radians(0.352)


@dataclass(frozen=True, slots=True)
class MergedScan:
    scan: Scan
    source: NDArray[np.uint8]


def grid_bins(bin_rad: float, laser: Scan | None = None) -> int:
    """Bins over the full circle: 2 pi / bin_rad, or the laser's own spacing when that is within 2 %."""
    if not (math.isfinite(bin_rad) and bin_rad > 0.0):
        raise ValueError(f"bin_rad must be a positive angle, got {bin_rad}")
    if laser is not None and len(laser.angles_rad) >= 2:
        step = abs(float(laser.angles_rad[-1] - laser.angles_rad[0])) / (len(laser.angles_rad) - 1)
        if step > 0.0 and abs(step - bin_rad) <= _SNAP_TOLERANCE * bin_rad:
            bin_rad = step
    return max(1, round(2.0 * math.pi / bin_rad))


def grid_angles(bins: int) -> FloatArray:
    """Bin centres in [-pi, pi), ascending; bin k is centred on (k - bins // 2) * 2 pi / bins."""
    return (np.arange(bins, dtype=np.float64) - bins // 2) * (2.0 * math.pi / bins)


def _in_robot_frame(scan: Scan, mount: Pose2D, bins: int) -> tuple[NDArray[np.intp], FloatArray, FloatArray]:
    """Per beam: its robot-frame bin, the sort key (range for endpoints) and the value to write."""
    ranges = np.asarray(scan.ranges_m, dtype=float)
    finite = np.isfinite(ranges)
    # A beam without an endpoint still has a direction: that of a point at range_max along it.
    reach = np.where(finite, ranges, max(scan.range_max_m, 1e-3))
    a = np.asarray(scan.angles_rad, dtype=float) + mount.yaw_rad
    x = mount.x_m + reach * np.cos(a)
    y = mount.y_m + reach * np.sin(a)
    bearing = np.arctan2(y, x)
    width = 2.0 * math.pi / bins
    k = (np.rint(bearing / width).astype(np.intp) + bins // 2) % bins
    rho = np.hypot(x, y)
    key = np.where(finite, rho, np.where(np.isnan(ranges), _KEY_INVALID, np.where(ranges > 0, _KEY_FAR, _KEY_NEAR)))
    value = np.where(finite, rho, ranges)
    return k, key, value


def merge_scans(kinect: Scan | None, laser: Scan | None, *, kinect_mount: Pose2D = CENTRED,
                laser_mount: Pose2D = FACING_BACK, bin_rad: float = DEFAULT_BIN_RAD,
                blind_fill: str = "rep117", stamp_s: float | None = None) -> MergedScan:
    """The merged scan in the robot frame, nearest endpoint per bin; stamped at the later input unless given."""
    if blind_fill not in BLIND_FILLS:
        raise ValueError(f"blind_fill must be one of {', '.join(BLIND_FILLS)}, got {blind_fill!r}")
    inputs = [(s, m, src) for s, m, src in ((kinect, kinect_mount, SOURCE_KINECT), (laser, laser_mount, SOURCE_LASER))
              if s is not None]
    bins = grid_bins(bin_rad, laser)
    ranges = np.full(bins, np.nan)
    source = np.zeros(bins, dtype=np.uint8)
    if inputs:
        parts = [(*_in_robot_frame(s, m, bins), np.full(len(s.ranges_m), src, dtype=np.uint8)) for s, m, src in inputs]
        k, key, value, src = (np.concatenate(column) for column in zip(*parts, strict=True))
        order = np.lexsort((key, k))
        k_sorted = k[order]
        first = order[np.r_[True, k_sorted[1:] != k_sorted[:-1]]]  # the smallest key in each bin
        ranges[k[first]] = value[first]
        source[k[first]] = np.where(np.isfinite(value[first]), src[first], SOURCE_NONE)
    if blind_fill == "seed":
        ranges[source == SOURCE_NONE] = SEED_BLIND_RANGE_M
    scans = [s for s, _, _ in inputs]
    stamp = stamp_s if stamp_s is not None else max((s.stamp_s for s in scans), default=0.0)
    range_min = min((s.range_min_m for s in scans), default=0.0)
    range_max = max((s.range_max_m for s in scans), default=0.0)
    merged = Scan(stamp, frozen_array(grid_angles(bins)), frozen_array(ranges), range_min, range_max)
    return MergedScan(merged, frozen_array(source))


def merge_with_params(kinect: Scan | None, laser: Scan | None, params: LaserParams,
                      stamp_s: float | None = None) -> MergedScan:
    """merge_scans with the mounts, grid and blind-spot fill of `LaserParams`."""
    return merge_scans(kinect, laser,
                       kinect_mount=Pose2D(params.kinect_mount_x_m, params.kinect_mount_y_m,
                                           params.kinect_mount_yaw_rad),
                       laser_mount=Pose2D(params.mount_x_m, params.mount_y_m, params.mount_yaw_rad),
                       bin_rad=math.radians(params.bin_deg), blind_fill=params.blind_fill, stamp_s=stamp_s)


def with_kinect_beams(merged: MergedScan, kinect: Scan | None, kinect_mount: Pose2D = CENTRED) -> MergedScan:
    """The merged scan with each bin the Kinect won replaced by every Kinect endpoint in that bin.

    What a scan-matching backend matches and maps. The laser's grid (0.352 deg) has about four
    of the Kinect's 640 columns (0.09 deg) in each bin, and the nearest-wins rule keeps one:
    three quarters of the Kinect's returns, which pin the robot along a corridor where the laser's
    side walls cannot, would be lost, and the one kept is moved to the bin's centre. The bins
    keep seed 004's rule between the sensors (a bin the laser won stays the laser's); within a
    bin the Kinect won, its endpoints are kept at their own bearings. Beams come out in the
    robot frame, sorted by angle, with their sources.
    """
    if kinect is None:
        return merged
    bins = len(merged.scan.ranges_m)
    k, _, value = _in_robot_frame(kinect, kinect_mount, bins)
    won = np.asarray(merged.source) == SOURCE_KINECT
    keep = won[k] & np.isfinite(value)
    if not np.any(keep):
        return merged
    ranges = np.asarray(kinect.ranges_m, dtype=float)[keep]
    a = np.asarray(kinect.angles_rad, dtype=float)[keep] + kinect_mount.yaw_rad
    bearing = np.arctan2(kinect_mount.y_m + ranges * np.sin(a), kinect_mount.x_m + ranges * np.cos(a))
    angles = np.concatenate((np.asarray(merged.scan.angles_rad)[~won], bearing))
    values = np.concatenate((np.asarray(merged.scan.ranges_m)[~won], value[keep]))
    source = np.concatenate((np.asarray(merged.source)[~won], np.full(bearing.size, SOURCE_KINECT, dtype=np.uint8)))
    order = np.argsort(angles, kind="stable")
    s = merged.scan
    scan = Scan(s.stamp_s, frozen_array(angles[order]), frozen_array(values[order]), s.range_min_m, s.range_max_m)
    return MergedScan(scan, frozen_array(source[order]))


def kinect_within(scan: Scan, source: NDArray[np.uint8], reach_m: float) -> Scan:
    """The scan with its Kinect endpoints beyond `reach_m` set to NaN (the laser's beams untouched).

    Hector matches only what its map already reaches (`hector.match_range_m`: the scan's range
    less a margin); in the merged scan that range is the laser's, so the Kinect's newest returns
    ahead, beyond its last map update, would be matched. This applies the rule to the Kinect's own range.
    """
    r = np.asarray(scan.ranges_m)
    with np.errstate(invalid="ignore"):
        far = (np.asarray(source) == SOURCE_KINECT) & (r > reach_m)
    if not np.any(far):
        return scan
    return Scan(scan.stamp_s, scan.angles_rad, frozen_array(np.where(far, np.nan, r)), scan.range_min_m,
                scan.range_max_m)


def without_laser_edges(merged: MergedScan, laser: Scan, laser_mount: Pose2D, margin_rad: float) -> Scan:
    """The merged scan without the laser beams within `margin_rad` of the laser's field-of-view edges (NaN).

    What hector matches (it maps the whole scan). A laser facing backwards first sees the side
    walls ahead at the edges of its 270 degrees; as the robot drives on, its newest beams there
    land beyond what the map holds, on walls mapped once or not yet, and the map's edge pulls
    them, and the pose, back: the angular twin of the range frontier that `hector.match_range_m`
    keeps out. In the corridor that pull was most of hector's drift with the merged scan. A laser
    that sees all around has no edges and keeps every beam.
    """
    angles = np.asarray(laser.angles_rad, dtype=float)
    if margin_rad <= 0.0 or angles.size < 2:
        return merged.scan
    step = float(np.median(np.abs(np.diff(angles))))
    if float(angles.max() - angles.min()) + 1.5 * step >= 2.0 * math.pi:  # all around: no edges
        return merged.scan
    edges = np.array([angles.min(), angles.max()]) + laser_mount.yaw_rad
    bearing = np.asarray(merged.scan.angles_rad, dtype=float)
    gap = np.abs(np.angle(np.exp(1j * (bearing[:, None] - edges[None, :])))).min(axis=1)
    near = (np.asarray(merged.source) == SOURCE_LASER) & (gap < margin_rad)
    if not np.any(near):
        return merged.scan
    s = merged.scan
    return Scan(s.stamp_s, s.angles_rad, frozen_array(np.where(near, np.nan, np.asarray(s.ranges_m))),
                s.range_min_m, s.range_max_m)
