"""The relation metric of Kuemmerle et al. 2009, "On measuring the accuracy of SLAM algorithms".

A relation (t1, t2, dx, dy, dyaw) is the reference pose at t2 seen from the
pose at t1. The error of a trajectory on it is the difference between its own
relative pose at (t1, t2) and the relation: translational |(dx, dy)_est -
(dx, dy)_ref|, rotational |wrap(dyaw_est - dyaw_ref)|, averaged over all
relations (with their standard deviation; the squared errors as well).
Poses at t1 and t2 are interpolated in the trajectory (linear in position,
shortest way in yaw), as Cartographer's relations tool does, so the score does
not depend on the trajectory being sampled exactly at the relation stamps; a
stamp outside the trajectory, or further than `max_gap_s` from its nearest
pose, leaves the relation unscored (and counted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Relation:
    t1_s: float
    t2_s: float
    dx_m: float
    dy_m: float
    dyaw_rad: float


@dataclass(frozen=True, slots=True)
class RelationErrors:
    translation_m: Array  # per scored relation
    rotation_rad: Array
    unscored: int

    def summary(self) -> dict[str, float | int]:
        t, r = self.translation_m, self.rotation_rad
        n = int(t.size)
        if n == 0:
            nan = math.nan
            return {"relations": 0, "unscored": self.unscored, "trans_mean_m": nan, "trans_std_m": nan,
                    "trans_sq_mean_m2": nan, "trans_max_m": nan, "rot_mean_deg": nan, "rot_std_deg": nan,
                    "rot_sq_mean_deg2": nan}
        deg = np.degrees(r)
        return {"relations": n, "unscored": self.unscored,
                "trans_mean_m": float(t.mean()), "trans_std_m": float(t.std()),
                "trans_sq_mean_m2": float(np.mean(t * t)), "trans_max_m": float(t.max()),
                "rot_mean_deg": float(deg.mean()), "rot_std_deg": float(deg.std()),
                "rot_sq_mean_deg2": float(np.mean(deg * deg))}


def interpolate_poses(stamps_s: Array, poses: Array, query_s: Array) -> Array:
    """Poses (x, y, yaw) at `query_s`; NaN rows outside [first stamp, last stamp]. Stamps must increase."""
    stamps_s, poses, query_s = np.asarray(stamps_s, float), np.asarray(poses, float), np.asarray(query_s, float)
    yaw = np.unwrap(poses[:, 2])
    out = np.stack([np.interp(query_s, stamps_s, poses[:, 0]), np.interp(query_s, stamps_s, poses[:, 1]),
                    np.interp(query_s, stamps_s, yaw)], axis=1)
    outside = (query_s < stamps_s[0]) | (query_s > stamps_s[-1])
    out[outside] = np.nan
    return out


def relative_poses(a: Array, b: Array) -> Array:
    """Pose b seen from pose a, row by row: (dx, dy, dyaw) in a's frame."""
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap(b[:, 2] - a[:, 2])], axis=1)


def wrap(angle: Array) -> Array:
    return np.mod(np.asarray(angle) + math.pi, 2 * math.pi) - math.pi  # type: ignore[no-any-return]


def relation_errors(stamps_s: Array, poses: Array, relations: list[Relation],
                    max_gap_s: float = 0.5) -> RelationErrors:
    """Translational and rotational error of a trajectory (N stamps, N x 3 poses) on each relation."""
    stamps_s = np.asarray(stamps_s, dtype=float)
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    if len(stamps_s) != len(poses):
        raise ValueError("relation_errors: stamps and poses differ in length")
    if len(stamps_s) < 2 or not relations:
        return RelationErrors(np.zeros(0), np.zeros(0), len(relations))
    order = np.argsort(stamps_s, kind="stable")
    stamps_s, poses = stamps_s[order], poses[order]
    rel = np.array([[r.t1_s, r.t2_s, r.dx_m, r.dy_m, r.dyaw_rad] for r in relations])
    p1 = interpolate_poses(stamps_s, poses, rel[:, 0])
    p2 = interpolate_poses(stamps_s, poses, rel[:, 1])
    ok = np.isfinite(p1[:, 0]) & np.isfinite(p2[:, 0])
    ok &= (_gap(stamps_s, rel[:, 0]) <= max_gap_s) & (_gap(stamps_s, rel[:, 1]) <= max_gap_s)
    est = relative_poses(p1[ok], p2[ok])
    ref = rel[ok, 2:]
    trans = np.hypot(est[:, 0] - ref[:, 0], est[:, 1] - ref[:, 1])
    rot = np.abs(wrap(est[:, 2] - ref[:, 2]))
    return RelationErrors(trans, rot, int((~ok).sum()))


def _gap(stamps_s: Array, query_s: Array) -> Array:
    """Distance in time from each query to its nearest trajectory stamp."""
    i = np.clip(np.searchsorted(stamps_s, query_s), 1, len(stamps_s) - 1)
    return np.minimum(np.abs(query_s - stamps_s[i - 1]), np.abs(stamps_s[i] - query_s))  # type: ignore[no-any-return]
