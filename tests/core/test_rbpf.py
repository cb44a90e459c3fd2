"""The particle filter: N_eff, systematic resampling, the motion model, and maps shared copy-on-write."""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from core import rbpf
from core.hector import ScanInput
from core.params import GridParams, HectorParams, RbpfParams
from core.records import OdomDelta, Pose2D
from core.scan_match import MatchOptions
from core.tiled_grid import TiledGrid

sys.path.insert(0, str(Path(__file__).parent))
from test_scan_match import room_scan  # noqa: E402


def test_effective_sample_size_follows_the_formula() -> None:
    assert rbpf.effective_sample_size(np.full(10, 0.1)) == pytest.approx(10.0)
    one_hot = np.zeros(10)
    one_hot[3] = 1.0
    assert rbpf.effective_sample_size(one_hot) == pytest.approx(1.0)
    w = np.array([0.5, 0.25, 0.125, 0.125])
    assert rbpf.effective_sample_size(w) == pytest.approx(1.0 / np.sum(w**2))


def test_normalised_weights_survive_huge_log_weights() -> None:
    w = rbpf.normalised_weights([-1e6, -1e6 + math.log(3.0)])
    np.testing.assert_allclose(w, [0.25, 0.75])


def test_systematic_resampling_is_proportional_repeatable_and_leaves_numpy_alone() -> None:
    weights = np.array([0.1, 0.2, 0.3, 0.4])
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    picks = rbpf.seeded_systematic_resample(np.repeat(weights, 25) / 25, (0, 1))
    assert np.array_equal(np.random.get_state()[1], before)  # the global generator is untouched
    counts = np.bincount(picks // 25, minlength=4)
    # Systematic resampling draws each particle floor(N w) or ceil(N w) times.
    assert np.all(np.abs(counts - 100 * weights) <= 1)
    assert np.array_equal(picks, rbpf.seeded_systematic_resample(np.repeat(weights, 25) / 25, (0, 1)))
    assert not np.array_equal(picks, rbpf.seeded_systematic_resample(np.repeat(weights, 25) / 25, (0, 2)))


def test_motion_model_spread_matches_gmapping_sigmas() -> None:
    params = RbpfParams(scan_odometry="off")
    delta = Pose2D(1.0, 0.0, 0.5)
    rng = np.random.default_rng(4)
    draws = np.array([[p.x_m, p.y_m, p.yaw_rad] for p in
                      (rbpf.draw_from_motion(Pose2D(0.0, 0.0, 0.0), delta, params, rng) for _ in range(4000))])
    sigmas = rbpf.motion_sigmas(delta, params)
    np.testing.assert_allclose(sigmas, [0.1 * 1.0 + 0.1 * 0.5, 0.1 * 0.5 + 0.03 * 1.0, 0.2 * 0.5 + 0.2 * 1.0])
    # Noise is added in the frame of the motion: the yaw spread is exact, x and y are rotated a little.
    assert np.std(draws[:, 2]) == pytest.approx(sigmas[2], rel=0.05)
    assert np.mean(draws[:, 0]) == pytest.approx(1.0, abs=0.01)


def _scan_input(pose_from: Pose2D, pose_to: Pose2D, fov_rad: float = 2 * math.pi) -> ScanInput:
    delta = pose_to.relative_to(pose_from)
    odom = OdomDelta(0.0, delta.x_m, delta.y_m, delta.yaw_rad)
    return ScanInput(room_scan(pose_to, beams=180, fov_rad=fov_rad), odom)


def test_particle_maps_are_shared_until_written() -> None:
    params = RbpfParams(particles=8, seed=3)
    hector, grid = HectorParams(), GridParams(beam_step=1)
    start = Pose2D(0.0, 0.0, 0.0)
    state = rbpf.step(rbpf.RbpfState(), _scan_input(start, start), params, hector, grid)
    first = state.particles[0].grid
    assert all(p.grid is first for p in state.particles)  # one map for all after the first scan
    # Change one particle's map: the others keep theirs, tile for tile.
    patched = first.patch(-1.0, -1.0, 1.0, 1.0)
    values = np.array(patched.logodds)
    values[10, 10] = 5.0
    changed = first.with_patch(replace(patched, logodds=values))
    assert changed.tiles is not first.tiles
    assert not np.array_equal(changed.patch(-1.0, -1.0, 1.0, 1.0).logodds, first.patch(-1.0, -1.0, 1.0, 1.0).logodds)
    assert changed.shares_tiles_with(first) == len(first.tiles) - 1  # only the written tile was copied
    assert all(p.grid is first for p in state.particles[1:])


def test_a_filter_update_weighs_resamples_and_keeps_maps_apart() -> None:
    params = RbpfParams(particles=10, seed=5, linearUpdate=0.2)
    hector, grid = HectorParams(), GridParams(beam_step=1)
    poses = [Pose2D(0.1 * k, 0.02 * k, 0.01 * k) for k in range(8)]
    state = rbpf.step(rbpf.RbpfState(), _scan_input(poses[0], poses[0]), params, hector, grid)
    for a, b in zip(poses, poses[1:], strict=False):  # a Kinect-wide view from here on: tiles behind stay shared
        state = rbpf.step(state, _scan_input(a, b, math.radians(57)), params, hector, grid)
    assert state.updates >= 2
    best = state.best_pose()
    assert math.hypot(best.x_m - poses[-1].x_m, best.y_m - poses[-1].y_m) < 0.05
    assert 1.0 <= state.neff <= params.particles
    grids = {id(p.grid) for p in state.particles}
    # After an update every particle has written its own scan, except copies of one parent that share it.
    assert 1 <= len(grids) <= params.particles
    total_tiles = sum(len(p.grid.tiles) for p in state.particles)
    distinct = len({id(t) for p in state.particles for t in p.grid.tiles.values()})
    assert distinct < total_tiles  # memory is shared between particles
    path = rbpf.path_of(state.particles[state.best_index()].path)
    assert len(path) == state.updates + 1


def test_tiled_grid_round_trips_a_patch() -> None:
    tiled = TiledGrid(0.05, tile_cells=16)
    patch = tiled.patch(-0.5, -0.5, 0.5, 0.5)
    values = np.array(patch.logodds)
    values[3, 4] = 2.0
    written = tiled.with_patch(replace(patch, logodds=values))
    assert len(written.tiles) == 1 and len(tiled.tiles) == 0
    dense = written.to_grid()
    assert dense is not None and float(np.asarray(dense.logodds).max()) == 2.0


def test_the_tracker_extends_its_own_map_between_updates_and_leaves_the_particles_alone() -> None:
    # A 57-degree view driven 0.8 m, short of the 1 m filter update, with wheels that read 25 % long.
    params = RbpfParams(particles=6, seed=2)
    hector, grid = HectorParams(), GridParams(beam_step=1)
    fov = math.radians(57)
    poses = [Pose2D(-1.5 + 0.05 * k, 0.1, 0.0) for k in range(17)]
    first = ScanInput(room_scan(poses[0], beams=180, fov_rad=fov), OdomDelta(0.0, 0.0, 0.0, 0.0))
    state = rbpf.step(rbpf.RbpfState(), first, params, hector, grid)
    first_map = state.particles[0].grid
    for a, b in zip(poses, poses[1:], strict=False):
        delta = b.relative_to(a)
        odom = OdomDelta(0.0, 1.25 * delta.x_m, delta.y_m, delta.yaw_rad)
        state = rbpf.step(state, ScanInput(room_scan(b, beams=180, fov_rad=fov), odom), params, hector, grid)
    assert state.updates == 0
    assert all(p.grid is first_map for p in state.particles)  # the particles' maps wait for the update
    assert state.track_grid is not None and state.track_grid is not first_map
    assert state.track_anchor is not None and state.track_anchor.x_m >= hector.map_update_distance_m - 0.06
    best = state.best_pose()
    assert math.hypot(best.x_m - (poses[-1].x_m - poses[0].x_m), best.y_m) < 0.03


def test_a_refused_match_and_a_kept_one_are_weighed_on_one_scale() -> None:
    # On a map with nothing in it the scan says nothing: every pose is as likely, so a particle whose
    # match is refused (minimumScore) and one whose match is kept must get the same weight.
    hector = HectorParams()
    particle = rbpf.Particle(Pose2D(0.0, 0.0, 0.0), TiledGrid(0.05), 0.0, None)
    since = Pose2D(1.0, 0.0, 0.2)
    points = rbpf.sensor_points(_scan_input(since, since), hector.max_range_m)
    levels = rbpf.local_levels(particle.grid, since, points, hector.levels)
    options = MatchOptions(iterations=4, residual_sigma=hector.residual_sigma, check_guess=False)
    weights = []
    for minimum in (0.0, 0.5):
        params = RbpfParams(minimumScore=minimum)
        _, log_weight, _ = rbpf.propose(particle, since, points, levels, params, options, np.random.default_rng(1))
        weights.append(log_weight)
    assert weights[0] == pytest.approx(-0.5 * len(points) / RbpfParams().ogain, rel=1e-6)
    assert weights[1] == pytest.approx(weights[0], rel=1e-6)
