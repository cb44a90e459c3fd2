"""Records that only dataset logs produce, next to the core records (`Scan`, `OdomDelta`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.records import OdomDelta, Pose2D, Scan


@dataclass(frozen=True, slots=True)
class LandmarkSighting:
    """A range/bearing observation of a point landmark, in the robot frame.

    `landmark_id` is the dataset's own identity of the landmark (MRCLAM subject
    number, DLR circle id) or -1 when the log does not say which one it is.
    """

    stamp_s: float
    range_m: float
    bearing_rad: float
    landmark_id: int = -1


@dataclass(frozen=True, slots=True)
class LaserMount:
    """Where the laser sits in the robot frame, from this time on (CARMEN PARAM, ROBOTLASER1)."""

    stamp_s: float
    pose: Pose2D


@dataclass(frozen=True, slots=True)
class LandmarkTruth:
    """A surveyed landmark position in the dataset's world frame."""

    landmark_id: int
    x_m: float
    y_m: float


@dataclass(frozen=True, slots=True)
class GraphVertex:
    """g2o VERTEX_SE2: an initial pose estimate of node `node_id`."""

    node_id: int
    pose: Pose2D


@dataclass(frozen=True, slots=True)
class GraphEdge:
    """g2o EDGE_SE2: node `to_id` seen from node `from_id`, with its 3x3 information matrix."""

    from_id: int
    to_id: int
    delta: Pose2D
    information: NDArray[np.float64]


LogRecord = Scan | OdomDelta | LandmarkSighting | LaserMount


def odom_between(stamp_s: float, previous: Pose2D, current: Pose2D) -> OdomDelta:
    """The delta from one cumulative odometry pose to the next, in the robot frame at `previous`."""
    rel = current.relative_to(previous)
    return OdomDelta(stamp_s, rel.x_m, rel.y_m, rel.yaw_rad)
