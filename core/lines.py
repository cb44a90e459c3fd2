"""Line landmarks: RANSAC on the slice (seed 002 Table 1) and the (rho, alpha) observation model.

Extraction, after seed 002: the points are ordered by bearing, so a sample is
a run of consecutive good points; the sample line's consensus (points within
`inlier_m`) must reach `min_points`; the consensus is refit by total least
squares, and if that refit explains the points worse than R^2 `min_r2` the
sample line is kept instead. Each accepted line removes its points; the
greedy search repeats until no line is found.

Representation: an infinite line by its normal, (rho, alpha) with
x cos(alpha) + y sin(alpha) = rho. Seed 002 projected the world origin onto
each line to get a point landmark, which depends on where the origin is (it
made their landmarks cluster around the origin and degenerates for lines
through it). (rho, alpha) in the world frame is intrinsic to the wall: the
robot's pose enters only the observation model below, whose Jacobians are
exact and tested. In the robot frame the normal always points away from the
robot (rho >= 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from core.depth import SlicePoints
from core.params import LineParams
from core.records import Scan, frozen_array, wrap_angle

Matrix = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class LineFeature:
    """A fitted line in the robot frame, with the extent of its points for drawing."""

    rho_m: float
    alpha_rad: float
    sigma_rho_m: float
    sigma_alpha_rad: float
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    points: int


@dataclass(frozen=True, slots=True)
class Lines:
    features: tuple[LineFeature, ...]


def normalise(rho: float, alpha: float) -> tuple[float, float]:
    """The same line with rho >= 0."""
    if rho < 0:
        return -rho, wrap_angle(alpha + math.pi)
    return rho, wrap_angle(alpha)


def fit_tls(x: Matrix, y: Matrix) -> tuple[float, float, float]:
    """Total least squares line through points: (rho, alpha, residual rms)."""
    mx, my = float(np.mean(x)), float(np.mean(y))
    dx, dy = x - mx, y - my
    sxx, syy, sxy = float(dx @ dx), float(dy @ dy), float(dx @ dy)
    alpha = 0.5 * math.atan2(-2.0 * sxy, syy - sxx)  # normal direction minimising the spread along it
    rho = mx * math.cos(alpha) + my * math.sin(alpha)
    rho, alpha = normalise(rho, alpha)
    residual = x * math.cos(alpha) + y * math.sin(alpha) - rho
    return rho, alpha, float(np.sqrt(np.mean(residual * residual)))


def r_squared(x: Matrix, y: Matrix, rho: float, alpha: float) -> float:
    """1 - (squared distances to the line) / (total spread): 1 is a perfect line."""
    d = x * math.cos(alpha) + y * math.sin(alpha) - rho
    spread = float(np.sum((x - x.mean()) ** 2 + (y - y.mean()) ** 2))
    return 1.0 - float(d @ d) / spread if spread > 0 else 0.0


def extract_lines(points: SlicePoints, params: LineParams, rng: np.random.Generator) -> Lines:
    good = np.isfinite(points.x_m) & np.isfinite(points.y_m)
    x_all, y_all = points.x_m[good], points.y_m[good]
    # Far points are noisy (z^2) and sparse; decimating keeps the fit cheap without losing walls.
    step = max(1, x_all.size // params.max_points) if params.max_points > 0 else 1
    x_all, y_all = x_all[::step], y_all[::step]
    remaining = np.ones(x_all.size, dtype=bool)
    found: list[LineFeature] = []
    for _ in range(params.max_lines):
        feature, used = _best_line(x_all, y_all, remaining, params, rng)
        if feature is None:
            break
        found.append(feature)
        remaining &= ~used
    return Lines(tuple(found))


def scan_line_points(scan: Scan) -> SlicePoints:
    """A robot-frame scan (the merged Kinect + laser scan) as points for `extract_lines`, in bearing order.

    RANSAC samples runs of consecutive points, so the order starts after the scan's widest run of
    beams without an endpoint (the blind spot): a wall straight behind the robot, across the
    scan's +-pi seam, stays one run. The scan is at the laser's spacing (0.352 deg), so all of its
    points are used: `max_points` thins the Kinect slice's 640 columns (0.09 deg) to about that.
    """
    r = np.asarray(scan.ranges_m, dtype=np.float64)
    a = np.asarray(scan.angles_rad, dtype=np.float64)
    finite = np.isfinite(r)
    start = 0
    if finite.any() and not finite.all():
        missing = np.r_[~finite, ~finite]  # twice round, for a gap across the seam
        edges = np.diff(np.r_[0, missing.astype(np.int8), 0])
        begins, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        widest = int(np.argmax(np.minimum(ends - begins, r.size)))
        start = int(ends[widest]) % r.size
    r, a, finite = np.roll(r, -start), np.roll(a, -start), np.roll(finite, -start)
    reach = np.where(finite, r, 0.0)
    x = np.where(finite, reach * np.cos(a), np.nan)
    y = np.where(finite, reach * np.sin(a), np.nan)
    none = np.zeros(r.size, dtype=bool)
    return SlicePoints(scan.stamp_s, -1, frozen_array(x), frozen_array(y), frozen_array(none), frozen_array(none))


def extract_scan_lines(scan: Scan, params: LineParams, rng: np.random.Generator) -> Lines:
    """RANSAC lines of a robot-frame scan: `extract_lines` on all its points (see `scan_line_points`)."""
    return extract_lines(scan_line_points(scan), replace(params, max_points=0), rng)


def fit_tls_many(sx: Matrix, sy: Matrix) -> tuple[Matrix, Matrix, Matrix]:
    """`fit_tls` for many samples at once: rows of sx, sy are samples. Returns rho, alpha, rms arrays."""
    mx, my = sx.mean(axis=1), sy.mean(axis=1)
    dx, dy = sx - mx[:, None], sy - my[:, None]
    sxx, syy, sxy = (dx * dx).sum(axis=1), (dy * dy).sum(axis=1), (dx * dy).sum(axis=1)
    alpha = 0.5 * np.arctan2(-2.0 * sxy, syy - sxx)
    c, s = np.cos(alpha), np.sin(alpha)
    rho = mx * c + my * s
    rms = np.sqrt(np.mean((dx * c[:, None] + dy * s[:, None]) ** 2, axis=1))
    flip = rho < 0
    return np.where(flip, -rho, rho), np.where(flip, alpha + math.pi, alpha), rms


def _best_line(x: Matrix, y: Matrix, remaining: NDArray[np.bool_], params: LineParams,
               rng: np.random.Generator) -> tuple[LineFeature | None, NDArray[np.bool_]]:
    """One greedy round: all RANSAC samples of this round scored at once, the best refit."""
    idx = np.flatnonzero(remaining)
    n = params.sample_points
    if idx.size < max(n, params.min_points):
        return None, remaining
    starts = rng.integers(0, idx.size - n + 1, size=params.iterations)
    samples = idx[starts[:, None] + np.arange(n)[None, :]]  # runs of consecutive good points
    rho_s, alpha_s, rms_s = fit_tls_many(x[samples], y[samples])
    usable = (samples[:, -1] - samples[:, 0] <= 2 * n) & (rms_s <= params.inlier_m)  # no gap, really a line
    distance = np.abs(x[None, :] * np.cos(alpha_s)[:, None] + y[None, :] * np.sin(alpha_s)[:, None] - rho_s[:, None])
    consensus = remaining[None, :] & (distance <= params.inlier_m)
    counts = np.where(usable, consensus.sum(axis=1), 0)
    for best in np.argsort(-counts)[:3]:  # the best few samples, in case the best one is not one wall
        if counts[best] < params.min_points:
            break
        chosen = _contiguous(x, y, consensus[best], float(alpha_s[best]), params.max_gap_m)
        if chosen.sum() < params.min_points:
            continue
        cx, cy = x[chosen], y[chosen]
        rho, alpha, rms = fit_tls(cx, cy)
        if r_squared(cx, cy, rho, alpha) < params.min_r2:
            # seed 002: keep the sample line when the consensus fit is poor
            rho, alpha = normalise(float(rho_s[best]), float(alpha_s[best]))
        feature = _feature(cx, cy, rho, alpha, rms, params)
        if feature is not None:
            return feature, chosen
    return None, remaining


def _contiguous(x: Matrix, y: Matrix, consensus: NDArray[np.bool_], alpha: float,
                max_gap_m: float) -> NDArray[np.bool_]:
    """The longest run of consensus points along the line without a gap over `max_gap_m`.

    An infinite line's consensus also collects points of other objects that
    happen to lie on it (chair legs in a row, a far wall crossed at a point);
    one wall is one unbroken run.
    """
    idx = np.flatnonzero(consensus)
    along = -x[idx] * math.sin(alpha) + y[idx] * math.cos(alpha)
    order = np.argsort(along)
    breaks = np.flatnonzero(np.diff(along[order]) > max_gap_m)
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks + 1, [idx.size]])
    longest = int(np.argmax(ends - starts))
    keep = np.zeros_like(consensus)
    keep[idx[order[starts[longest]: ends[longest]]]] = True
    return keep


def _feature(x: Matrix, y: Matrix, rho: float, alpha: float, rms: float, params: LineParams) -> LineFeature | None:
    direction = np.array([-math.sin(alpha), math.cos(alpha)])
    along = x * direction[0] + y * direction[1]
    length = float(along.max() - along.min())
    if length < params.min_length_m:
        return None
    foot = np.array([rho * math.cos(alpha), rho * math.sin(alpha)])
    p0, p1 = foot + direction * along.min(), foot + direction * along.max()
    count = x.size
    # Uncertainty of a TLS fit: the centroid's offset and the slope over the line's length.
    sigma_rho = max(params.sigma_rho_floor_m, rms / math.sqrt(count))
    sigma_alpha = max(params.sigma_alpha_floor_rad, rms * math.sqrt(12.0 / count) / max(length, 1e-3))
    return LineFeature(rho, alpha, sigma_rho, sigma_alpha, float(p0[0]), float(p0[1]), float(p1[0]),
                       float(p1[1]), count)


# --- observation model ---------------------------------------------------------------


def observe_line(pose: Matrix, line: Matrix) -> tuple[Matrix, Matrix, Matrix]:
    """Expected (rho, alpha) in the robot frame of a world line, and d/d pose (2x3), d/d line (2x2).

    The normal is flipped when needed so that the expected rho is >= 0, like
    the measured one; the Jacobian rows flip with it.
    """
    x, y, th = pose
    rho_w, alpha_w = line
    c, s = math.cos(alpha_w), math.sin(alpha_w)
    rho = rho_w - (x * c + y * s)
    alpha = alpha_w - th
    H_pose = np.array([[-c, -s, 0.0], [0.0, 0.0, -1.0]])
    H_line = np.array([[1.0, x * s - y * c], [0.0, 1.0]])
    if rho < 0:
        rho, alpha = -rho, alpha + math.pi
        H_pose[0] *= -1.0
        H_line[0] *= -1.0
    return np.array([rho, wrap_angle(alpha)]), H_pose, H_line


def line_to_world(pose: Matrix, rho_m: float, alpha_rad: float) -> tuple[Matrix, Matrix, Matrix]:
    """World (rho, alpha) of a robot-frame line, and d/d pose (2x3), d/d (rho, alpha) (2x2)."""
    x, y, th = pose
    alpha_w = alpha_rad + th
    c, s = math.cos(alpha_w), math.sin(alpha_w)
    rho_w = rho_m + x * c + y * s
    d_rho_d_alpha = -x * s + y * c
    G_pose = np.array([[c, s, d_rho_d_alpha], [0.0, 0.0, 1.0]])
    G_z = np.array([[1.0, d_rho_d_alpha], [0.0, 1.0]])
    return np.array([rho_w, wrap_angle(alpha_w)]), G_pose, G_z


def line_segments(lines: Lines) -> Matrix:
    """(n, 4) endpoints x0, y0, x1, y1 in the robot frame, for drawing."""
    return frozen_array(np.array([[f.x0_m, f.y0_m, f.x1_m, f.y1_m] for f in lines.features]).reshape(-1, 4))
