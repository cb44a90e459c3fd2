"""The relation metric of Kuemmerle et al. 2009 on relations generated from a known ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.relations import Relation, interpolate_poses, relation_errors, relative_poses


def truth_trajectory(n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 100.0, n)
    poses = np.stack([5 * np.cos(t / 10), 5 * np.sin(t / 10), t / 10 + math.pi / 2], axis=1)
    return t, poses


def relations_from(t: np.ndarray, poses: np.ndarray, step: int = 5) -> list[Relation]:
    i = np.arange(0, len(t) - step)
    rel = relative_poses(poses[i], poses[i + step])
    return [Relation(float(t[a]), float(t[a + step]), *map(float, r)) for a, r in zip(i, rel, strict=True)]


def test_the_truth_scores_zero_and_a_rigid_motion_changes_nothing() -> None:
    t, poses = truth_trajectory()
    relations = relations_from(t, poses)
    assert relation_errors(t, poses, relations).translation_m.max() == pytest.approx(0.0, abs=1e-9)
    # the metric is relative: moving and turning the whole trajectory must not change it
    c, s = math.cos(0.7), math.sin(0.7)
    moved = np.stack([c * poses[:, 0] - s * poses[:, 1] + 3, s * poses[:, 0] + c * poses[:, 1] - 2,
                      poses[:, 2] + 0.7], axis=1)
    errors = relation_errors(t, moved, relations)
    assert errors.translation_m.max() == pytest.approx(0.0, abs=1e-9)
    assert errors.rotation_rad.max() == pytest.approx(0.0, abs=1e-9)


def test_a_known_perturbation_gives_its_known_error() -> None:
    # The tail of the trajectory (from index 100) is shifted by 0.3 m: only relations that
    # straddle index 100 see it, each with exactly 0.3 m, and no rotational error.
    t, poses = truth_trajectory()
    relations = relations_from(t, poses, step=5)
    est = poses.copy()
    est[100:, 0] += 0.3
    errors = relation_errors(t, est, relations)
    straddle = np.array([r.t1_s < t[100] <= r.t2_s for r in relations])
    assert errors.unscored == 0
    assert errors.translation_m[straddle] == pytest.approx(0.3, abs=1e-9)
    assert errors.translation_m[~straddle] == pytest.approx(0.0, abs=1e-9)
    assert errors.rotation_rad == pytest.approx(0.0, abs=1e-9)
    summary = errors.summary()
    assert summary["trans_mean_m"] == pytest.approx(0.3 * straddle.mean())
    assert summary["trans_sq_mean_m2"] == pytest.approx(0.09 * straddle.mean())


def test_a_turned_pose_gives_the_chord_error_from_it_and_none_to_it() -> None:
    t, poses = truth_trajectory()
    relations = relations_from(t, poses, step=5)
    est = poses.copy()
    est[50, 2] += 0.05
    errors = relation_errors(t, est, relations)
    from_k = np.array([r.t1_s == t[50] for r in relations])
    to_k = np.array([r.t2_s == t[50] for r in relations])
    length = math.hypot(relations[50].dx_m, relations[50].dy_m)
    # seen from a pose turned by 0.05 rad, the other end moves along a chord of 2 |d| sin(0.025)
    assert errors.translation_m[from_k] == pytest.approx(2 * length * math.sin(0.025), abs=1e-9)
    assert errors.translation_m[to_k] == pytest.approx(0.0, abs=1e-9)
    assert errors.rotation_rad[from_k | to_k] == pytest.approx(0.05, abs=1e-9)
    assert errors.summary()["rot_mean_deg"] == pytest.approx(2 * math.degrees(0.05) / len(relations))


def test_noisy_trajectory_seeded_error_matches_the_noise() -> None:
    rng = np.random.default_rng(7)
    t, poses = truth_trajectory(400)
    relations = relations_from(t, poses, step=3)
    est = poses + np.column_stack([rng.normal(0, 0.01, (400, 2)), np.zeros(400)])
    mean = relation_errors(t, est, relations).summary()["trans_mean_m"]
    # difference of two independent 2D Gaussians (sigma 0.01 each): Rayleigh mean sqrt(2)*0.01*sqrt(pi/2)
    assert mean == pytest.approx(math.sqrt(2) * 0.01 * math.sqrt(math.pi / 2), rel=0.1)


def test_stamps_between_poses_are_interpolated_and_outside_ones_unscored() -> None:
    t = np.array([0.0, 1.0, 2.0])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, math.pi - 0.1], [2.0, 0.0, -math.pi + 0.1]])
    mid = interpolate_poses(t, poses, np.array([1.5]))[0]
    assert mid[0] == pytest.approx(1.5) and abs(mid[2]) == pytest.approx(math.pi, abs=1e-9)  # through pi, not 0
    errors = relation_errors(t, poses, [Relation(0.5, 1.5, 1.0, 0.0, 0.0), Relation(-1.0, 1.0, 0, 0, 0)])
    assert errors.unscored == 1 and errors.translation_m.size == 1
