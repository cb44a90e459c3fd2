"""Which scan the grids and the scan-matching backends see (`frontend.scan`, issue 12 / seed 004).

- kinect: the band pseudo-scan of the depth frame, at the Kinect's mount (every frame);
- laser: the laser scan, matched in its own frame at the laser's mount;
- merged: seed 004's merged scan of both, already in the robot frame (mount zero).

The laser and the merged scan exist only on the frames that bring a laser scan
(a URG runs at 10 Hz, the Kinect at 30 Hz): on the others `select_scan` returns
None and the callers carry the odometry over to the next frame that has one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.params import SCAN_SOURCES, LaserParams
from core.records import Pose2D, Scan
from core.scan_merge import CENTRED, kinect_within, merge_with_params, with_kinect_beams, without_laser_edges


@dataclass(frozen=True, slots=True)
class SelectedScan:
    """The scan a backend matches with its sensor's mount, and the same scan in the robot frame to draw and map."""

    scan: Scan
    mount: Pose2D
    in_robot_frame: Scan
    source: NDArray[np.uint8] | None = None  # per beam of in_robot_frame: 0 none, 1 Kinect, 2 laser
    match_scan: Scan | None = None  # what hector matches, when not all of `scan` (core.scan_merge.without_laser_edges)


def kinect_mount(params: LaserParams) -> Pose2D:
    return Pose2D(params.kinect_mount_x_m, params.kinect_mount_y_m, params.kinect_mount_yaw_rad)


def laser_mount(params: LaserParams) -> Pose2D:
    return Pose2D(params.mount_x_m, params.mount_y_m, params.mount_yaw_rad)


def needs_laser(choice: str) -> bool:
    """Whether a `frontend.scan` choice needs laser scans; an unknown choice is a ValueError."""
    if choice not in SCAN_SOURCES:
        raise ValueError(f"frontend.scan: {choice!r} is not one of {', '.join(SCAN_SOURCES)}")
    return choice != "kinect"


def select_scan(choice: str, kinect: Scan | None, laser: Scan | None, params: LaserParams,
                match_margin_m: float = 0.5) -> SelectedScan | None:
    """The scan of `choice` for this frame, or None when it needs a laser scan and the frame has none."""
    if not needs_laser(choice):
        if kinect is None:
            return None
        # The window and the EKF grid have always drawn the pseudo-scan as it is (the Kinect mount is zero
        # by default); a scan-matching backend composes the mount itself.
        return SelectedScan(kinect, kinect_mount(params), kinect)
    if laser is None:
        return None
    if choice == "laser":
        alone = merge_with_params(None, laser, params)  # binned into the robot frame, nothing else merged in
        return SelectedScan(laser, laser_mount(params), alone.scan, alone.source)
    merged = merge_with_params(kinect, laser, params)
    mapped = with_kinect_beams(merged, kinect, kinect_mount(params)) if params.kinect_beams == "all" else merged
    matched = without_laser_edges(mapped, laser, laser_mount(params), math.radians(params.match_edge_margin_deg))
    if kinect is not None:
        matched = kinect_within(matched, mapped.source, max(kinect.range_max_m - match_margin_m,
                                                             0.5 * kinect.range_max_m))
    return SelectedScan(mapped.scan, CENTRED, merged.scan, merged.source, matched)
