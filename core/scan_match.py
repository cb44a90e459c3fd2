"""Gauss-Newton scan-to-map matching on an interpolated occupancy map (seed 001 Eq. 12-15).

Following Kohlbrecher et al. 2011 (Hector SLAM), the map value M(P) is
interpolated bilinearly between the four nearest cell centres, so it has a
gradient everywhere; Hector's value is the occupancy probability, ours the
occupied evidence (`ProbabilityMap.of` says why). A scan's endpoints S_i(xi), moved
by the pose xi = (x, y, yaw), should land on occupied cells: the matcher
minimises sum_i (1 - M(S_i(xi)))^2 with Gauss-Newton steps

    dxi = H^-1 sum_i [grad M(S_i) dS_i/dxi]^T [1 - M(S_i)],
    H   = sum_i [grad M(S_i) dS_i/dxi]^T [grad M(S_i) dS_i/dxi],

on each level of a multi-resolution map, coarse to fine, so the coarse
level's wider basin brings the fine level close enough to converge.

Beyond the seed: an optional Gaussian prior on the pose (the odometry
prediction, or a particle's sample) is added to the normal equations. Where
the scan constrains the pose well it changes nothing; where it does not (a
long corridor seen through 57 degrees, where H has a near-zero eigenvalue
along the corridor) it keeps the pose where the wheels put it instead of
letting it slide. `degeneracy` reports how close H is to that case.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.grid import GridMap
from core.records import Pose2D, Scan, wrap_angle

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ProbabilityMap:
    """A grid's map values for matching, in [0, 1], ready for interpolation (computed once per map change)."""

    values: NDArray[np.float64]  # (rows, cols), rows along y
    resolution_m: float
    origin_x_m: float
    origin_y_m: float

    @staticmethod
    def of(grid: GridMap, saturation_logodds: float = 1.7) -> ProbabilityMap:
        """The map value the matcher climbs: occupied evidence, 0 for free and unknown alike, 1 when saturated.

        Hector climbs the occupancy probability itself. On a young map, where a
        wall has been hit once (p = 0.7) and free space read once (p = 0.4),
        the step from free (0.4) to unknown (0.5) is as steep as the wall's and
        pulls endpoints out through the free space; counting only occupied
        evidence leaves the walls as the one thing to climb.
        """
        values = np.clip(np.asarray(grid.logodds, dtype=np.float64) / saturation_logodds, 0.0, 1.0)
        return ProbabilityMap(values, grid.resolution_m, grid.origin_x_m, grid.origin_y_m)


@dataclass(frozen=True, slots=True)
class PosePrior:
    """A Gaussian belief about the pose before matching: mean and information (inverse covariance)."""

    mean: Pose2D
    information: FloatArray  # 3x3


@dataclass(frozen=True, slots=True)
class MatchOptions:
    iterations: int = 10  # Gauss-Newton steps per level at most
    residual_sigma: float = 0.2  # scale of (1 - M): weighs the scan against the prior
    min_points: int = 10
    converged_step: float = 2e-4  # stop a level when the step is below this (m and rad)
    check_guess: bool = True  # also refine the guess on the fine level alone and keep the better fit


@dataclass(frozen=True, slots=True)
class MatchResult:
    pose: Pose2D
    information: FloatArray  # 3x3: scan term H / sigma^2 (+ prior) at the finest level
    scan_information: FloatArray  # 3x3: the scan term alone
    score: float  # mean interpolated map value at the endpoints, 0..1
    cost: float  # final objective (scan + prior), for likelihoods
    iterations: int
    points: int
    degeneracy: float  # 0 = a well-constrained match, 1 = the scan fixes no translation along some direction
    matched: bool  # False when there were too few points or no map: the pose is the initial guess


def scan_points(scan: Scan, max_range_m: float = math.inf) -> FloatArray:
    """The endpoints of a scan's finite returns in the robot frame, (N, 2)."""
    r = np.asarray(scan.ranges_m, dtype=np.float64)
    a = np.asarray(scan.angles_rad, dtype=np.float64)
    ok = np.isfinite(r) & (r > 0) & (r <= max_range_m)
    return np.column_stack((r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])))


def transform(points: FloatArray, pose: FloatArray) -> FloatArray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.column_stack((pose[0] + c * points[:, 0] - s * points[:, 1],
                            pose[1] + s * points[:, 0] + c * points[:, 1]))


def interpolate(pmap: ProbabilityMap, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
    """M at world points and its gradient dM/d(x, y), bilinear between cell centres.

    Points outside the map (or within half a cell of its edge) read 0, as
    unknown cells do, with zero gradient, so they neither pull nor push.
    """
    m, gx, gy = _bilinear(pmap, xy[:, 0], xy[:, 1])
    return m, np.column_stack((gx, gy))


def _bilinear(pmap: ProbabilityMap, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Value and gradient (x, y) of the map at points; written for few numpy calls (it is the matcher's loop)."""
    inv = 1.0 / pmap.resolution_m
    u = (x - pmap.origin_x_m) * inv - 0.5  # continuous column, cell centres at integers
    v = (y - pmap.origin_y_m) * inv - 0.5
    c0, r0 = np.floor(u), np.floor(v)
    du, dv = u - c0, v - r0
    rows, cols = pmap.values.shape
    outside = (c0 < 0) | (c0 >= cols - 1) | (r0 < 0) | (r0 >= rows - 1)
    flat = (r0 * cols + c0).astype(np.intp)
    flat[outside] = 0
    table = pmap.values.ravel()
    m00, m01 = table[flat], table[flat + 1]
    m10, m11 = table[flat + cols], table[flat + cols + 1]
    bottom, left = m01 - m00, m10 - m00
    twist = m11 - m01 - left  # m11 - m10 - m01 + m00
    m = m00 + du * bottom + dv * (left + du * twist)
    gx = (bottom + dv * twist) * inv
    gy = (left + du * twist) * inv
    m[outside] = 0.0
    gx[outside] = 0.0
    gy[outside] = 0.0
    return m, gx, gy


def residuals_and_jacobian(pmap: ProbabilityMap, points: FloatArray,
                           pose: FloatArray) -> tuple[FloatArray, FloatArray]:
    """r_i = 1 - M(S_i(xi)) and dr_i/dxi, (N,) and (N, 3).

    With S_i = R(yaw) p_i + t, dS_i/dt is the identity and dS_i/dyaw = (-ry, rx) for the
    rotated point (rx, ry), so dr/dxi = -(gx, gy, gy rx - gx ry).
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    px, py = points[:, 0], points[:, 1]
    rx = c * px - s * py
    ry = s * px + c * py
    m, gx, gy = _bilinear(pmap, rx + pose[0], ry + pose[1])
    jac = np.empty((px.shape[0], 3))
    jac[:, 0] = -gx
    jac[:, 1] = -gy
    jac[:, 2] = gx * ry - gy * rx
    return 1.0 - m, jac


def match(levels: Sequence[ProbabilityMap], points: FloatArray, guess: Pose2D, options: MatchOptions,
          prior: PosePrior | None = None) -> MatchResult:
    """The pose that lays the scan's endpoints on the map, coarse level first."""
    xi = np.array([guess.x_m, guess.y_m, guess.yaw_rad])
    if points.shape[0] < options.min_points or not levels:
        return _unmatched(guess, points.shape[0], prior)
    start = xi.copy()
    total_iterations = 0
    for pmap in levels:
        xi, used = _refine(pmap, points, xi, options, prior)
        total_iterations += used
    if len(levels) > 1 and options.check_guess:
        # A coarse level's blocky cells can pull a good guess (the odometry's) out of the fine level's
        # basin; refining the guess on the fine level alone as well and keeping the better fit costs one
        # level and never does worse than either path.
        direct, used = _refine(levels[-1], points, start, options, prior)
        total_iterations += used
        if _cost(levels[-1], points, direct, options, prior) < _cost(levels[-1], points, xi, options, prior):
            xi = direct
    r, jac = residuals_and_jacobian(levels[-1], points, xi)
    w = 1.0 / options.residual_sigma**2
    scan_info = w * jac.T @ jac
    info = scan_info + (prior.information if prior is not None else 0.0)
    cost = w * float(r @ r) + _prior_cost(xi, prior)
    return MatchResult(Pose2D(float(xi[0]), float(xi[1]), float(xi[2])), info, scan_info,
                       float(np.mean(1.0 - r)), cost, total_iterations, points.shape[0],
                       degeneracy(scan_info), True)


def _refine(pmap: ProbabilityMap, points: FloatArray, xi: FloatArray, options: MatchOptions,
            prior: PosePrior | None) -> tuple[FloatArray, int]:
    """Gauss-Newton steps on one level, damped Levenberg-Marquardt style.

    Plain Gauss-Newton assumes small residuals; a young map's walls read
    well below 1, and the undamped step then overshoots a cell and walks
    off. A step that raises the cost is refused and the damping raised.
    Each trial's residuals and Jacobian are kept, so an accepted step costs
    one map lookup.
    """
    w = 1.0 / options.residual_sigma**2
    r, jac = residuals_and_jacobian(pmap, points, xi)
    cost = w * float(r @ r) + _prior_cost(xi, prior)
    damping = 1e-3
    used = 0
    while used < options.iterations:
        used += 1
        hessian, gradient = _normal_equations(r, jac, xi, w, prior)
        step = -np.linalg.solve(hessian + damping * np.diag(np.diag(hessian)), gradient)
        trial = xi + step
        trial[2] = wrap_angle(float(trial[2]))
        r_t, jac_t = residuals_and_jacobian(pmap, points, trial)
        trial_cost = w * float(r_t @ r_t) + _prior_cost(trial, prior)
        if trial_cost <= cost:
            gain = cost - trial_cost
            xi, cost, r, jac = trial, trial_cost, r_t, jac_t
            damping = max(damping / 3.0, 1e-7)
            if np.all(np.abs(step) < options.converged_step) or gain <= 1e-6 * max(cost, 1e-12):
                break
        else:
            damping *= 8.0
            if damping > 1e4:
                break
    return xi, used


def _cost(pmap: ProbabilityMap, points: FloatArray, xi: FloatArray, options: MatchOptions,
          prior: PosePrior | None) -> float:
    xy = transform(points, xi)
    m, _, _ = _bilinear(pmap, xy[:, 0], xy[:, 1])
    r = 1.0 - m
    return float(r @ r) / options.residual_sigma**2 + _prior_cost(xi, prior)


def _normal_equations(r: FloatArray, jac: FloatArray, xi: FloatArray, w: float,
                      prior: PosePrior | None) -> tuple[FloatArray, FloatArray]:
    hessian = w * jac.T @ jac
    gradient = w * jac.T @ r
    if prior is not None:
        hessian = hessian + prior.information
        gradient = gradient + prior.information @ _prior_delta(xi, prior)
    hessian = hessian + 1e-9 * np.eye(3)  # a map with no gradient yet (empty) must not make H singular
    return hessian, gradient


def _prior_delta(xi: FloatArray, prior: PosePrior) -> FloatArray:
    mean = prior.mean
    return np.array([xi[0] - mean.x_m, xi[1] - mean.y_m, wrap_angle(float(xi[2]) - mean.yaw_rad)])


def _prior_cost(xi: FloatArray, prior: PosePrior | None) -> float:
    if prior is None:
        return 0.0
    d = _prior_delta(xi, prior)
    return float(d @ prior.information @ d)


def _unmatched(guess: Pose2D, points: int, prior: PosePrior | None) -> MatchResult:
    info = prior.information if prior is not None else np.zeros((3, 3))
    return MatchResult(guess, info, np.zeros((3, 3)), 0.0, 0.0, 0, points, 1.0, False)


def degeneracy(scan_information: FloatArray) -> float:
    """1 - (smallest / largest eigenvalue) of the translational information.

    A corridor seen end-on constrains the pose across it but not along it:
    the ratio drops towards 0 and this measure rises towards 1.
    """
    eig = np.linalg.eigvalsh(scan_information[:2, :2])
    if eig[-1] <= 1e-12:
        return 1.0
    return float(1.0 - max(eig[0], 0.0) / eig[-1])
