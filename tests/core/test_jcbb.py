"""JCBB: joint compatibility through a shared pose error, ambiguity, and the joint NIS as the filter's own."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core import ekf
from core.jcbb import UNPAIRED, Sightings, individual_costs, jcbb, joint_nis
from core.params import EkfParams

PARAMS = EkfParams(sigma_range_m=0.05, sigma_range_per_m2=0.0, sigma_bearing_rad=0.01)


def state_with(landmarks: list[tuple[float, float]], yaw_sd: float, landmark_sd: float = 0.01) -> ekf.EkfState:
    """The robot at the origin heading +x with heading sigma `yaw_sd`, landmarks known to `landmark_sd`."""
    x = np.concatenate([[0.0, 0.0, 0.0], np.array(landmarks, dtype=float).reshape(-1)])
    P = np.diag([1e-6, 1e-6, yaw_sd**2] + [landmark_sd**2] * (2 * len(landmarks)))
    return ekf.EkfState(x, P)


def seen(points: list[tuple[float, float]], rotate_rad: float = 0.0) -> Sightings:
    """Sightings of world points from the origin, all bearings off by `rotate_rad` (a heading error)."""
    pts = np.array(points, dtype=float)
    return Sightings.measured(np.hypot(pts[:, 0], pts[:, 1]), np.arctan2(pts[:, 1], pts[:, 0]) - rotate_rad, PARAMS)


def test_a_common_heading_error_is_jointly_compatible_and_opposite_errors_are_not() -> None:
    state = state_with([(3.0, 0.0), (0.0, 3.0)], yaw_sd=0.1)
    common = seen([(3.0, 0.0), (0.0, 3.0)], rotate_rad=0.2)  # 2 sigma, both the same way: one heading error
    opposite = Sightings(common.ranges_m, common.bearings_rad + np.array([0.0, 0.4]), common.noise)
    for sightings in (common, opposite):  # each pairing passes its own gate in both cases
        assert np.all(np.diag(individual_costs(state, sightings, PARAMS).d2) <= 9.21)
    assert jcbb(state, common, individual_costs(state, common, PARAMS), 9.21).pairs == (0, 1)
    assert joint_nis(state, opposite, {0: 0, 1: 1}) > 30.0  # no single heading explains both
    result = jcbb(state, opposite, individual_costs(state, opposite, PARAMS), 9.21)
    assert sum(j >= 0 for j in result.pairs) <= 1


def test_a_sighting_between_two_landmarks_is_ambiguous() -> None:
    state = state_with([(3.0, 0.15), (3.0, -0.15)], yaw_sd=0.05)
    sightings = seen([(3.0, 0.0)])
    result = jcbb(state, sightings, individual_costs(state, sightings, PARAMS), 9.21)
    assert result.pairs == (UNPAIRED,)
    assert result.ambiguous == (True,)
    alone = state_with([(3.0, 0.15), (3.0, -3.0)], yaw_sd=0.05)
    result = jcbb(alone, sightings, individual_costs(alone, sightings, PARAMS), 9.21)
    assert result.pairs == (0,) and result.ambiguous == (False,)


def test_one_more_pairing_that_fits_is_no_evidence() -> None:
    """A mapped landmark and its unmapped neighbour: pairing B with landmark 1 or with landmark 2 fits either
    way once A pins the pose, so B stays unpaired while A (unambiguous) is kept."""
    state = state_with([(4.0, 0.0), (2.0, 2.3), (2.0, 1.7)], yaw_sd=0.05, landmark_sd=0.1)
    sightings = seen([(4.0, 0.0), (2.0, 2.0)])
    result = jcbb(state, sightings, individual_costs(state, sightings, PARAMS), 9.21)
    assert result.pairs[0] == 0
    assert result.pairs[1] == UNPAIRED and result.ambiguous[1]


def test_joint_nis_is_the_nis_of_the_stacked_update() -> None:
    rng = np.random.default_rng(4)
    state = state_with([(3.0, 1.0), (-1.0, 2.5), (2.0, -2.0)], yaw_sd=0.2, landmark_sd=0.1)
    A = rng.normal(size=(9, 9)) * 0.02
    state = ekf.EkfState(state.x, state.P + A @ A.T)  # correlated
    sightings = seen([(3.1, 0.9), (2.0, -2.2)], rotate_rad=0.05)
    _, diagnostics = ekf.update(state, [0, 2], np.stack([sightings.ranges_m, sightings.bearings_rad], axis=1), PARAMS)
    assert joint_nis(state, sightings, {0: 0, 1: 2}) == pytest.approx(diagnostics.nis, rel=1e-9)


def test_carried_noise_widens_the_gate() -> None:
    state = state_with([(3.0, 0.0)], yaw_sd=0.02)
    sightings = seen([(3.0, 0.0)], rotate_rad=0.1)
    assert individual_costs(state, sightings, PARAMS).d2[0, 0] > 9.21
    wide = Sightings(sightings.ranges_m, sightings.bearings_rad, sightings.noise + np.diag([0.0, 0.05**2]))
    assert individual_costs(state, wide, PARAMS).d2[0, 0] < 9.21
    assert math.isfinite(jcbb(state, wide, individual_costs(state, wide, PARAMS), 9.21).nis)
