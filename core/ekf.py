"""EKF-SLAM after "SLAM for Dummies", with every step derived and tested.

State `[x, y, theta, l1x, l1y, l2x, l2y, ...]` in the start frame.
- predict: odometry motion model; the full covariance is propagated, including
  the robot-landmark cross-covariances (P_rl <- F P_rl), the term that
  PythonRobotics' EKF-SLAM was reported to skip.
- update: range-bearing (points) and rho-alpha (lines, core/lines.py)
  observations stacked into one update, angle residuals wrapped, Joseph-form
  covariance (filterpy.kalman.update's, computed for a sparse H).
- augment: a new landmark from one observation, with its full
  cross-covariance to everything already in the state.

The seed's EKF failed under translation and needed its gain skewed; a filter
built from correct Jacobians needs neither (tests check them by finite
differences and check consistency with NEES in simulation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.params import EkfParams
from core.records import OdomDelta, frozen_array, wrap_angle

Matrix = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class EkfState:
    x: Matrix  # (3 + 2n,)
    P: Matrix  # (3 + 2n, 3 + 2n)

    @property
    def landmark_count(self) -> int:
        return (self.x.size - 3) // 2

    def landmark_xy(self, index: int) -> tuple[float, float]:
        return float(self.x[3 + 2 * index]), float(self.x[4 + 2 * index])

    def landmarks_xy(self) -> Matrix:
        return self.x[3:].reshape(-1, 2)


@dataclass(frozen=True, slots=True)
class UpdateDiagnostics:
    innovation: Matrix  # (2k,) range, bearing residuals
    nis: float
    dof: int


def initial_state(sigma_xy_m: float = 1e-4, sigma_yaw_rad: float = 1e-4) -> EkfState:
    """The robot at the origin of its start frame, known exactly (the map is defined from there)."""
    P = np.diag([sigma_xy_m**2, sigma_xy_m**2, sigma_yaw_rad**2])
    return EkfState(frozen_array(np.zeros(3)), frozen_array(P))


def motion(pose: Matrix, odom: OdomDelta) -> Matrix:
    """Pose after an odometry delta expressed in the robot frame."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return np.array([x + c * odom.dx_m - s * odom.dy_m, y + s * odom.dx_m + c * odom.dy_m,
                     wrap_angle(th + odom.dyaw_rad)])


def motion_jacobians(pose: Matrix, odom: OdomDelta) -> tuple[Matrix, Matrix]:
    """d motion / d pose (F, 3x3) and d motion / d (dx, dy, dyaw) (G, 3x3)."""
    th = pose[2]
    c, s = math.cos(th), math.sin(th)
    F = np.array([[1.0, 0.0, -s * odom.dx_m - c * odom.dy_m],
                  [0.0, 1.0, c * odom.dx_m - s * odom.dy_m],
                  [0.0, 0.0, 1.0]])
    G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return F, G


def odometry_noise(odom: OdomDelta, params: EkfParams) -> Matrix:
    """Covariance of (dx, dy, dyaw): proportional to distance driven and angle turned.

    The Create's odometry errors are biases (wheel scale, tyre scrub) more than
    noise; a white-noise model is consistent only if its sigmas cover the bias
    accumulated between corrections, hence the generous defaults (checked by
    the NEES of 20 simulated loops).
    """
    distance = math.hypot(odom.dx_m, odom.dy_m)
    # A spin in place still moves the centre a little (wheel slip), hence the per-radian term.
    sigma_xy = params.sigma_dist_per_m * distance + params.sigma_xy_per_rad * abs(odom.dyaw_rad) + 1e-5
    sigma_yaw = params.sigma_yaw_per_rad * abs(odom.dyaw_rad) + params.sigma_yaw_per_m * distance + 1e-5
    return np.diag([sigma_xy**2, sigma_xy**2, sigma_yaw**2])


def predict(state: EkfState, odom: OdomDelta, params: EkfParams) -> EkfState:
    pose = state.x[:3]
    F, G = motion_jacobians(pose, odom)
    x = state.x.copy()
    x[:3] = motion(pose, odom)
    P = state.P.copy()
    P[:3, :3] = F @ state.P[:3, :3] @ F.T + G @ odometry_noise(odom, params) @ G.T
    P[:3, 3:] = F @ state.P[:3, 3:]
    P[3:, :3] = P[:3, 3:].T
    return EkfState(frozen_array(x), frozen_array(P))


def observe(pose: Matrix, landmark: Matrix) -> Matrix:
    """Expected (range, bearing) of a landmark from a pose."""
    dx, dy = landmark[0] - pose[0], landmark[1] - pose[1]
    return np.array([math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - pose[2])])


def observation_jacobians(pose: Matrix, landmark: Matrix) -> tuple[Matrix, Matrix]:
    """d (range, bearing) / d pose (2x3) and / d landmark (2x2)."""
    dx, dy = landmark[0] - pose[0], landmark[1] - pose[1]
    q = dx * dx + dy * dy
    r = math.sqrt(q)
    H_landmark = np.array([[dx / r, dy / r], [-dy / q, dx / q]])
    H_pose = np.hstack([-H_landmark, np.array([[0.0], [-1.0]])])
    return H_pose, H_landmark


def measurement_noise(range_m: float, params: EkfParams) -> Matrix:
    """Range noise grows with range squared, like the Kinect's depth noise."""
    sigma_r = params.sigma_range_m + params.sigma_range_per_m2 * range_m * range_m
    return np.diag([sigma_r**2, params.sigma_bearing_rad**2])


def observation_model(state: EkfState, indices: list[int]) -> tuple[Matrix, Matrix]:
    """Stacked expected observations (2k,) and Jacobian H (2k x n) for landmark indices."""
    n = state.x.size
    pose = state.x[:3]
    H = np.zeros((2 * len(indices), n))
    expected = np.zeros(2 * len(indices))
    for row, index in enumerate(indices):
        landmark = state.x[3 + 2 * index: 5 + 2 * index]
        H_pose, H_landmark = observation_jacobians(pose, landmark)
        H[2 * row: 2 * row + 2, :3] = H_pose
        H[2 * row: 2 * row + 2, 3 + 2 * index: 5 + 2 * index] = H_landmark
        expected[2 * row: 2 * row + 2] = observe(pose, landmark)
    return expected, H


@dataclass(frozen=True, slots=True)
class Measurement:
    """One observation of landmark `index`: a point (range, bearing) or a line (rho, alpha)."""

    index: int
    kind: str  # "point" or "line"
    z: Matrix  # (2,); the second component is an angle in both kinds
    R: Matrix  # (2, 2)


def predict_measurement(state: EkfState, m: Measurement) -> tuple[Matrix, Matrix, Matrix]:
    """Expected z, d z / d pose (2x3) and d z / d landmark (2x2) for one measurement."""
    pose = state.x[:3]
    landmark = state.x[3 + 2 * m.index: 5 + 2 * m.index]
    if m.kind == "line":
        from core.lines import observe_line

        return observe_line(pose, landmark)
    H_pose, H_landmark = observation_jacobians(pose, landmark)
    return observe(pose, landmark), H_pose, H_landmark


def update_mixed(state: EkfState, measurements: list[Measurement]) -> tuple[EkfState, UpdateDiagnostics]:
    """One stacked EKF update; angle residuals wrapped; Joseph form (`sparse_joseph_update`)."""
    if not measurements:
        return state, UpdateDiagnostics(np.zeros(0), 0.0, 0)
    k = len(measurements)
    H = np.zeros((2 * k, state.x.size))
    residual = np.zeros(2 * k)
    R = np.zeros((2 * k, 2 * k))
    for row, m in enumerate(measurements):
        expected, H_pose, H_landmark = predict_measurement(state, m)
        rows = slice(2 * row, 2 * row + 2)
        H[rows, :3] = H_pose
        H[rows, 3 + 2 * m.index: 5 + 2 * m.index] = H_landmark
        residual[rows] = m.z - expected
        R[rows, rows] = m.R
    residual[1::2] = (residual[1::2] + math.pi) % (2 * math.pi) - math.pi
    x, P, nis = sparse_joseph_update(state.x, state.P, residual, R, H)
    x[2] = wrap_angle(float(x[2]))
    return EkfState(frozen_array(x), frozen_array(P)), UpdateDiagnostics(frozen_array(residual), nis, 2 * k)


def sparse_joseph_update(x: Matrix, P: Matrix, residual: Matrix, R: Matrix, H: Matrix) -> tuple[Matrix, Matrix,
                                                                                                 float]:
    """The Kalman update in Joseph form, (I - KH) P (I - KH)^T + K R K^T, in O(n^2) for a sparse H.

    The same covariance as filterpy's `kalman.update` (tests/core/test_ekf_jacobians.py checks it), which
    forms the dense n x n products: O(n^3), 40 ms a sighting with 300 landmarks (Victoria Park).
    An EKF-SLAM H touches the pose and a few landmarks, so with PH' = P H' (n x m) the same
    expression is P - K PH'^T - PH' K^T + K S K^T. Returns x, P (symmetrised) and the NIS.
    """
    cols = np.flatnonzero(np.any(H != 0.0, axis=0))
    Hc = H[:, cols]
    PHt = P[:, cols] @ Hc.T
    S = Hc @ PHt[cols] + R
    K = np.linalg.solve(S, PHt.T).T
    nis = float(residual @ np.linalg.solve(S, residual))
    KPHt = K @ PHt.T
    P_new = P - KPHt - KPHt.T + K @ S @ K.T
    return x + K @ residual, 0.5 * (P_new + P_new.T), nis


def update(state: EkfState, indices: list[int], measured: Matrix,
           params: EkfParams) -> tuple[EkfState, UpdateDiagnostics]:
    """Correct the state with point observations `measured` (k, 2: range, bearing) of landmarks `indices`."""
    z = np.asarray(measured, dtype=float).reshape(-1, 2)
    return update_mixed(state, [Measurement(i, "point", z[row], measurement_noise(float(z[row, 0]), params))
                                for row, i in enumerate(indices)])


def inverse_observation(pose: Matrix, range_m: float, bearing_rad: float) -> Matrix:
    angle = pose[2] + bearing_rad
    return np.array([pose[0] + range_m * math.cos(angle), pose[1] + range_m * math.sin(angle)])


def inverse_observation_jacobians(pose: Matrix, range_m: float, bearing_rad: float) -> tuple[Matrix, Matrix]:
    """d landmark / d pose (2x3) and d landmark / d (range, bearing) (2x2)."""
    angle = pose[2] + bearing_rad
    c, s = math.cos(angle), math.sin(angle)
    G_pose = np.array([[1.0, 0.0, -range_m * s], [0.0, 1.0, range_m * c]])
    G_z = np.array([[c, -range_m * s], [s, range_m * c]])
    return G_pose, G_z


def augment(state: EkfState, range_m: float, bearing_rad: float, params: EkfParams) -> EkfState:
    """Add a point landmark observed at (range, bearing), with its cross-covariances."""
    pose = state.x[:3]
    G_pose, G_z = inverse_observation_jacobians(pose, range_m, bearing_rad)
    return augment_with(state, inverse_observation(pose, range_m, bearing_rad), G_pose, G_z,
                        measurement_noise(range_m, params))


def augment_with(state: EkfState, landmark: Matrix, G_pose: Matrix, G_z: Matrix, R: Matrix) -> EkfState:
    """Append a 2-parameter landmark initialised from the pose: l = g(pose, z), z ~ N(., R)."""
    n = state.x.size
    x = np.concatenate([state.x, landmark])
    P = np.zeros((n + 2, n + 2))
    P[:n, :n] = state.P
    cross = G_pose @ state.P[:3, :]  # (2, n)
    P[n:, :n] = cross
    P[:n, n:] = cross.T
    P[n:, n:] = G_pose @ state.P[:3, :3] @ G_pose.T + G_z @ R @ G_z.T
    return EkfState(frozen_array(x), frozen_array(P))


def innovation_covariances(state: EkfState, range_m: float, bearing_rad: float,
                           params: EkfParams) -> tuple[Matrix, Matrix]:
    """Residuals (m, 2) and innovation covariances S (m, 2, 2) of one observation against every landmark.

    Used for the Mahalanobis gate; vectorised over the landmarks.
    """
    m = state.landmark_count
    pose = state.x[:3]
    L = state.landmarks_xy()
    d = L - pose[:2]
    q = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    r = np.sqrt(q)
    H_l = np.zeros((m, 2, 2))
    H_l[:, 0, 0], H_l[:, 0, 1] = d[:, 0] / r, d[:, 1] / r
    H_l[:, 1, 0], H_l[:, 1, 1] = -d[:, 1] / q, d[:, 0] / q
    H_r = np.concatenate([-H_l, np.tile(np.array([[0.0], [-1.0]]), (m, 1, 1))], axis=2)  # (m, 2, 3)
    P_rr = state.P[:3, :3]
    idx = 3 + 2 * np.arange(m)
    P_rl = np.stack([state.P[:3, idx], state.P[:3, idx + 1]], axis=2)  # (3, m, 2) -> per landmark (3, 2)
    P_rl = np.transpose(P_rl, (1, 0, 2))  # (m, 3, 2)
    P_ll = np.stack([np.stack([state.P[idx, idx], state.P[idx, idx + 1]], axis=1),
                     np.stack([state.P[idx + 1, idx], state.P[idx + 1, idx + 1]], axis=1)], axis=1)  # (m, 2, 2)
    cross = H_r @ P_rl @ np.transpose(H_l, (0, 2, 1))
    S = (H_r @ P_rr @ np.transpose(H_r, (0, 2, 1)) + cross + np.transpose(cross, (0, 2, 1))
         + H_l @ P_ll @ np.transpose(H_l, (0, 2, 1)) + measurement_noise(range_m, params))
    expected_bearing = np.arctan2(d[:, 1], d[:, 0]) - pose[2]
    residual = np.stack([range_m - r, (bearing_rad - expected_bearing + math.pi) % (2 * math.pi) - math.pi], axis=1)
    return residual, S


def remove_landmark(state: EkfState, index: int) -> EkfState:
    """The state without landmark `index`: its two rows and columns dropped (marginalised out)."""
    a = 3 + 2 * index
    keep = np.r_[0:a, a + 2: state.x.size]
    return EkfState(frozen_array(state.x[keep].copy()), frozen_array(state.P[np.ix_(keep, keep)].copy()))


def merge_landmarks(state: EkfState, keep: int, drop: int, sigma_m: float = 1e-4) -> EkfState:
    """Fuse landmark `drop` into `keep`: the update "they are one point" (l_keep - l_drop = 0 +- sigma_m), then
    `drop` marginalised out. Everything correlated with either moves with the fused estimate."""
    n = state.x.size
    a, b = 3 + 2 * keep, 3 + 2 * drop
    H = np.zeros((2, n))
    H[:, a: a + 2] = np.eye(2)
    H[:, b: b + 2] = -np.eye(2)
    residual = -(state.x[a: a + 2] - state.x[b: b + 2])
    x, P, _ = sparse_joseph_update(state.x, state.P, residual, np.eye(2) * sigma_m**2, H)
    fused = EkfState(frozen_array(x), frozen_array(P))
    return remove_landmark(fused, drop)
