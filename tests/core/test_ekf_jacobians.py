"""Every EKF Jacobian against central finite differences, and the filter's basic identities."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from core import ekf
from core.params import EkfParams
from core.records import OdomDelta

sys.path.insert(0, str(Path(__file__).parent))
from finite_differences import numeric_jacobian  # noqa: E402

POSES = [np.array([0.3, -1.2, 0.4]), np.array([2.0, 1.0, -2.9]), np.array([-1.0, 0.5, 3.1])]


@pytest.mark.parametrize("pose", POSES)
def test_motion_jacobians_match_finite_differences(pose: np.ndarray) -> None:
    odom = OdomDelta(0.0, 0.12, -0.03, 0.2)
    F, G = ekf.motion_jacobians(pose, odom)
    F_num = numeric_jacobian(lambda p: np.unwrap(ekf.motion(p, odom)), pose)
    F_num[2] = [0.0, 0.0, 1.0]  # the heading row: d(theta + dyaw)/dpose, unaffected by wrapping
    np.testing.assert_allclose(F[:2], F_num[:2], atol=1e-6)
    np.testing.assert_allclose(F[2], F_num[2], atol=1e-9)

    def by_odom(u: np.ndarray) -> np.ndarray:
        out = ekf.motion(pose, OdomDelta(0.0, u[0], u[1], u[2]))
        out[2] = pose[2] + u[2]  # unwrapped heading
        return out

    G_num = numeric_jacobian(by_odom, np.array([odom.dx_m, odom.dy_m, odom.dyaw_rad]))
    np.testing.assert_allclose(G, G_num, atol=1e-6)


@pytest.mark.parametrize("pose", POSES)
def test_observation_jacobians_match_finite_differences(pose: np.ndarray) -> None:
    landmark = pose[:2] + np.array([1.7, -0.8])

    def h_pose(p: np.ndarray) -> np.ndarray:
        z = ekf.observe(p, landmark)
        return np.array([z[0], math.atan2(math.sin(z[1]), math.cos(z[1]))])

    H_pose, H_landmark = ekf.observation_jacobians(pose, landmark)
    np.testing.assert_allclose(H_pose, numeric_jacobian(h_pose, pose), atol=1e-6)
    np.testing.assert_allclose(H_landmark, numeric_jacobian(lambda lm: ekf.observe(pose, lm), landmark), atol=1e-6)


@pytest.mark.parametrize("pose", POSES)
def test_inverse_observation_jacobians_match_finite_differences(pose: np.ndarray) -> None:
    r, b = 2.3, -0.6
    G_pose, G_z = ekf.inverse_observation_jacobians(pose, r, b)
    np.testing.assert_allclose(G_pose, numeric_jacobian(lambda p: ekf.inverse_observation(p, r, b), pose), atol=1e-6)
    np.testing.assert_allclose(
        G_z, numeric_jacobian(lambda z: ekf.inverse_observation(pose, z[0], z[1]), np.array([r, b])), atol=1e-6)


def test_inverse_observation_inverts_observe() -> None:
    pose = POSES[1]
    landmark = ekf.inverse_observation(pose, 2.5, 0.7)
    np.testing.assert_allclose(ekf.observe(pose, landmark), [2.5, 0.7], atol=1e-12)


def test_predict_propagates_cross_covariance() -> None:
    params = EkfParams()
    state = ekf.augment(ekf.initial_state(0.05, 0.05), 2.0, 0.3, params)
    moved = ekf.predict(state, OdomDelta(0.0, 0.5, 0.0, 0.4), params)
    F, _ = ekf.motion_jacobians(state.x[:3], OdomDelta(0.0, 0.5, 0.0, 0.4))
    np.testing.assert_allclose(moved.P[:3, 3:], F @ state.P[:3, 3:])
    np.testing.assert_allclose(moved.P, moved.P.T)
    assert np.all(np.linalg.eigvalsh(moved.P) > 0)


def known_landmark_state(robot_sigma: float, landmark_xy: tuple[float, float]) -> ekf.EkfState:
    """A robot at the origin and one landmark known to 1 mm, uncorrelated."""
    x = np.array([0.0, 0.0, 0.0, *landmark_xy])
    P = np.diag([robot_sigma**2, robot_sigma**2, robot_sigma**2, 1e-6, 1e-6])
    return ekf.EkfState(x, P)


def test_update_wraps_bearing_residual_and_reduces_uncertainty() -> None:
    params = EkfParams()
    # A landmark straight behind the robot: bearing near +-pi, where an unwrapped residual would be ~2 pi.
    state = known_landmark_state(0.1, (-2.0, 0.002))
    updated, diag = ekf.update(state, [0], np.array([[2.0, -math.pi + 0.001]]), params)
    assert abs(diag.innovation[1]) < 0.01
    assert np.linalg.det(updated.P[:3, :3]) < 0.1 * np.linalg.det(state.P[:3, :3])
    assert abs(updated.x[2]) < 0.05
    assert np.all(np.linalg.eigvalsh(updated.P) > 0)


def test_translation_is_corrected_not_only_rotation() -> None:
    """The seed's EKF failed under translation: a known landmark must pull a wrong x back."""
    params = EkfParams()
    state = known_landmark_state(1e-3, (3.0, 0.0))
    moved = ekf.predict(state, OdomDelta(0.0, 1.0, 0.0, 0.0), params)  # odometry says x = 1
    # The robot truly went 1.1 m: the landmark reads 1.9 m away.
    corrected, _ = ekf.update(moved, [0], np.array([[1.9, 0.0]]), params)
    assert 1.05 < corrected.x[0] < 1.11
    assert corrected.P[0, 0] < moved.P[0, 0]


def test_augment_cross_covariance_matches_linearisation() -> None:
    params = EkfParams()
    state = ekf.initial_state(0.2, 0.1)
    grown = ekf.augment(state, 2.0, 0.5, params)
    G_pose, _ = ekf.inverse_observation_jacobians(state.x, 2.0, 0.5)
    np.testing.assert_allclose(grown.P[3:, :3], G_pose @ state.P)
    np.testing.assert_allclose(grown.x[3:], ekf.inverse_observation(state.x, 2.0, 0.5))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_sparse_joseph_update_is_filterpys_dense_one(seed: int) -> None:
    from filterpy.kalman import update as dense_update

    rng = np.random.default_rng(seed)
    n = 3 + 2 * 12
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    x = rng.normal(size=n)
    H = np.zeros((4, n))
    H[:, :3] = rng.normal(size=(4, 3))
    H[0:2, 7:9] = rng.normal(size=(2, 2))
    H[2:4, 15:17] = rng.normal(size=(2, 2))
    R = np.diag(rng.uniform(0.01, 0.2, size=4))
    residual = rng.normal(size=4)
    x_sparse, P_sparse, nis = ekf.sparse_joseph_update(x, P, residual, R, H)
    x_dense, P_dense = dense_update(x, P, residual + H @ x, R, H)
    np.testing.assert_allclose(x_sparse, np.asarray(x_dense).reshape(-1), atol=1e-9)
    np.testing.assert_allclose(P_sparse, P_dense, atol=1e-9)
    S = H @ P @ H.T + R
    assert nis == pytest.approx(float(residual @ np.linalg.solve(S, residual)))
