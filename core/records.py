"""Immutable records that cross module and thread boundaries.

Units are SI (metres, radians, seconds). The robot frame is REP-103: x forward,
y left, yaw counter-clockwise. Arrays inside records are made read-only so a
record can be handed to another thread without copying.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def frozen_array(values: object, dtype: object = None) -> NDArray:  # type: ignore[type-arg]
    """A read-only copy-free view of `values` (copied only if it must be)."""
    array = np.asarray(values, dtype=dtype)  # type: ignore[call-overload]
    if array.flags.writeable:
        array = array.view()
        array.flags.writeable = False
    return array


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def wrap_angles(angles_rad: FloatArray) -> FloatArray:
    """Wrap an array of angles into [-pi, pi)."""
    return np.mod(np.asarray(angles_rad, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Pose2D:
    x_m: float
    y_m: float
    yaw_rad: float

    def compose(self, delta: Pose2D) -> Pose2D:
        """This pose followed by `delta` expressed in this pose's frame."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return Pose2D(
            self.x_m + c * delta.x_m - s * delta.y_m,
            self.y_m + s * delta.x_m + c * delta.y_m,
            (wrap_angle(self.yaw_rad + delta.yaw_rad)),
        )

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return Pose2D(
            -c * self.x_m - s * self.y_m,
            s * self.x_m - c * self.y_m,
            (wrap_angle(-self.yaw_rad)),
        )

    def relative_to(self, origin: Pose2D) -> Pose2D:
        """This pose expressed in the frame of `origin`."""
        return origin.inverse().compose(self)

    def transform_point(self, x_m: float, y_m: float) -> tuple[float, float]:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return self.x_m + c * x_m - s * y_m, self.y_m + s * x_m + c * y_m


@dataclass(frozen=True, slots=True)
class OdomDelta:
    """Motion since the previous delta, in the robot frame at the previous time.

    `dx_m`, `dy_m` and `dyaw_rad` are what the wheel encoders report; a
    differential drive gives dy_m close to zero, dataset logs may not.
    """

    stamp_s: float
    dx_m: float
    dy_m: float
    dyaw_rad: float

    @staticmethod
    def from_arc(stamp_s: float, distance_m: float, angle_rad: float) -> OdomDelta:
        """A wheel arc (distance travelled, heading change) as a pose delta.

        The chord of a constant-curvature arc points along the mean heading,
        which is exact for a differential drive between two encoder reads.
        """
        half = 0.5 * angle_rad
        chord = distance_m if abs(angle_rad) < 1e-9 else distance_m * math.sin(half) / half
        return OdomDelta(stamp_s, chord * math.cos(half), chord * math.sin(half), angle_rad)

    def as_pose(self) -> Pose2D:
        return Pose2D(self.dx_m, self.dy_m, self.dyaw_rad)

    def combined(self, later: OdomDelta) -> OdomDelta:
        """This delta followed by `later`, as one delta stamped at `later`."""
        pose = self.as_pose().compose(later.as_pose())
        return OdomDelta(later.stamp_s, pose.x_m, pose.y_m, self.dyaw_rad + later.dyaw_rad)


@dataclass(frozen=True, slots=True)
class Intrinsics:
    """Pinhole intrinsics of a depth camera, in pixels."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    @staticmethod
    def from_fov(width_px: int, height_px: int, hfov_deg: float, vfov_deg: float) -> Intrinsics:
        fx = 0.5 * width_px / math.tan(math.radians(hfov_deg) / 2.0)
        fy = 0.5 * height_px / math.tan(math.radians(vfov_deg) / 2.0)
        return Intrinsics(width_px, height_px, fx, fy, (width_px - 1) / 2.0, (height_px - 1) / 2.0)


@dataclass(frozen=True, slots=True)
class DepthFrame:
    """One depth image as a camera delivers it.

    `depth_mm` is uint16 millimetres with 0 for no reading; `player_index` is
    uint8 0 (nobody) or 1-6, or None when the backend cannot segment people.
    """

    stamp_s: float
    depth_mm: NDArray[np.uint16]
    player_index: NDArray[np.uint8] | None

    @staticmethod
    def from_sdk(stamp_s: float, raw: NDArray[np.uint16]) -> DepthFrame:
        """Decode the Kinect SDK layout `depth_mm << 3 | player_index`."""
        raw = np.asarray(raw, dtype=np.uint16)
        return DepthFrame(
            stamp_s,
            frozen_array(raw >> 3),
            frozen_array((raw & 7).astype(np.uint8)),
        )

    def to_sdk(self) -> NDArray[np.uint16]:
        """Encode back into the SDK layout (player 0 where unknown)."""
        packed = np.left_shift(self.depth_mm.astype(np.uint16), np.uint16(3))
        if self.player_index is not None:
            packed |= self.player_index.astype(np.uint16) & np.uint16(7)
        return packed


@dataclass(frozen=True, slots=True)
class Scan:
    """A planar scan in the robot frame (REP 117: NaN invalid, +inf beyond range)."""

    stamp_s: float
    angles_rad: FloatArray
    ranges_m: FloatArray
    range_min_m: float
    range_max_m: float


@dataclass(frozen=True, slots=True)
class Observation:
    """A landmark seen from the robot: range and bearing, with its point in the robot frame."""

    range_m: float
    bearing_rad: float
    column: int


@dataclass(frozen=True, slots=True)
class Landmark:
    """A mapped landmark with its 2x2 covariance and how often it was seen."""

    landmark_id: int
    x_m: float
    y_m: float
    cov_xx: float
    cov_xy: float
    cov_yy: float
    observations: int


@dataclass(frozen=True, slots=True)
class Truth:
    """Simulator ground truth at one time, in the world frame."""

    stamp_s: float
    pose: Pose2D
    people_xy_m: tuple[tuple[float, float], ...] = field(default_factory=tuple)


@dataclass(frozen=True, slots=True)
class LineLandmark:
    """A mapped infinite line x cos(alpha) + y sin(alpha) = rho, with the extent seen so far."""

    landmark_id: int
    rho_m: float
    alpha_rad: float
    var_rho: float
    cov_rho_alpha: float
    var_alpha: float
    observations: int
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
