"""GMapping-style Rao-Blackwellized particle filter SLAM (seed 001 Eq. 10-11, Grisetti et al. 2007).

Each particle carries a pose and its own grid map (tiles shared copy-on-write,
core.tiled_grid). Between filter updates the odometry is accumulated; once
the robot has moved `linearUpdate` or turned `angularUpdate`:

0. with `scan_odometry` on, every scan between updates is matched to the tracker's map (the best
   particle's, extended every hector map-update distance) to measure the motion since (`_track`);
1. each particle draws a pose from GMapping's motion model (srr, srt, str, stt);
2. the improved proposal: the scan is matched against the particle's own map
   from that draw, with the motion model as a Gaussian prior; the new pose is
   the mode of that Gaussian proposal (Grisetti et al. Eq. 18-19), as
   GMapping takes its matcher's result;
3. the importance weight is the Laplace estimate of the proposal's normaliser,
   eta = integral p(z | x, m) p(x | x', u) dx, from the match's cost and
   information (Eq. 20); costs are divided by `ogain` as GMapping smooths
   its likelihood, so one scan does not decide the whole filter;
4. selective resampling: only when N_eff = 1 / sum w^2 < resampleThreshold N,
   with filterpy's `systematic_resample`;
5. the scan is integrated into each surviving particle's map at its pose
   (once per distinct parent after resampling: copies share the result).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from filterpy.monte_carlo import systematic_resample
from numpy.typing import NDArray

from core.grid import GridMap
from core.hector import (
    ScanInput,
    integrate_tiled,
    match_options,
    odometry_prior,
    sensor_points,
)
from core.params import GridParams, HectorParams, RbpfParams
from core.records import Pose2D, wrap_angle
from core.scan_match import MatchOptions, MatchResult, PosePrior, ProbabilityMap, match
from core.tiled_grid import TiledGrid

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class PathNode:
    """One pose of a particle's trajectory; descendants share their ancestors' nodes."""

    stamp_s: float
    pose: Pose2D
    parent: PathNode | None


@dataclass(frozen=True, slots=True)
class Particle:
    pose: Pose2D  # at the last filter update
    grid: TiledGrid
    log_weight: float
    path: PathNode | None


@dataclass(frozen=True, slots=True)
class RbpfState:
    particles: tuple[Particle, ...] = ()
    since_update: Pose2D = Pose2D(0.0, 0.0, 0.0)  # odometry accumulated since the last filter update
    updates: int = 0
    resamples: int = 0
    neff: float = 0.0
    last_match: MatchResult | None = None  # the best particle's, at the last update (or the last tracked scan)
    track_levels: tuple[ProbabilityMap, ...] = ()  # the tracker's map around the robot, for scan odometry
    track_grid: TiledGrid | None = None  # the best particle's map at the last update, extended by the tracker
    track_anchor: Pose2D | None = None  # where (relative to that particle's pose) the tracker last extended it

    def best_index(self) -> int:
        return int(np.argmax([p.log_weight for p in self.particles])) if self.particles else 0

    def poses(self) -> FloatArray:
        """Every particle's current pose (N, 3): its pose at the last update moved by the odometry since."""
        out = np.zeros((len(self.particles), 3))
        for i, p in enumerate(self.particles):
            q = p.pose.compose(self.since_update)
            out[i] = (q.x_m, q.y_m, q.yaw_rad)
        return out

    def best_pose(self) -> Pose2D:
        if not self.particles:
            return self.since_update
        return self.particles[self.best_index()].pose.compose(self.since_update)


def path_of(node: PathNode | None) -> list[tuple[float, Pose2D]]:
    """A particle's trajectory, oldest first."""
    out = []
    while node is not None:
        out.append((node.stamp_s, node.pose))
        node = node.parent
    return out[::-1]


def normalised_weights(log_weights: Sequence[float]) -> FloatArray:
    lw = np.asarray(log_weights, dtype=np.float64)
    w = np.exp(lw - lw.max())
    return np.asarray(w / w.sum())


def effective_sample_size(weights: FloatArray) -> float:
    """N_eff = 1 / sum w_i^2 for normalised weights (Grisetti et al. Eq. 21)."""
    return float(1.0 / np.sum(np.square(weights)))


def seeded_systematic_resample(weights: FloatArray, seed: tuple[int, int]) -> NDArray[np.intp]:
    """filterpy's systematic resampling, made repeatable.

    filterpy draws its one uniform offset from numpy's global generator; we
    seed that generator for the call and restore its state after, so runs
    repeat exactly and nothing else sees the change.
    """
    saved = np.random.get_state()
    try:
        np.random.seed(np.random.SeedSequence(seed).generate_state(1)[0])
        return np.asarray(systematic_resample(weights), dtype=np.intp)
    finally:
        np.random.set_state(saved)


def motion_sigmas(delta: Pose2D, params: RbpfParams) -> FloatArray:
    """GMapping's MotionModel::drawFromMotion standard deviations for a relative motion.

    With scan odometry on, the motion between updates was measured by
    matching every scan, not by the wheels alone, and is that much better
    known: srr..stt (GMapping's wheel figures) are scaled by
    `scan_odometry_noise`. Left at the wheels' spread, a corridor's
    unconstrained direction let each update's match wander 0.5 m.
    """
    dx, dy, dth = abs(delta.x_m), abs(delta.y_m), abs(delta.yaw_rad)
    sxy = 0.3 * params.srr
    scale = params.scan_odometry_noise if params.scan_odometry == "on" else 1.0
    return scale * np.array([
        params.srr * dx + params.str * dth + sxy * dy,
        params.srr * dy + params.str * dth + sxy * dx,
        params.stt * dth + params.srt * math.hypot(dx, dy),
    ])


def draw_from_motion(pose: Pose2D, delta: Pose2D, params: RbpfParams, rng: np.random.Generator) -> Pose2D:
    noise = rng.normal(0.0, 1.0, 3) * motion_sigmas(delta, params)
    noisy = Pose2D(delta.x_m + noise[0], delta.y_m + noise[1], wrap_angle(delta.yaw_rad + noise[2]))
    return pose.compose(noisy)


def step(state: RbpfState, inputs: ScanInput, params: RbpfParams, hector: HectorParams,
         grid_params: GridParams) -> RbpfState:
    """Accumulate the odometry; run a filter update once the robot moved or turned enough."""
    if not state.particles:
        return _first_scan(inputs, params, hector, grid_params)
    state = replace(state, since_update=state.since_update.compose(inputs.odom.as_pose()))
    if params.scan_odometry == "on" and state.track_levels:
        state = _track(state, state.since_update, inputs, params, hector, grid_params)
    since = state.since_update
    if math.hypot(since.x_m, since.y_m) < params.linearUpdate and abs(since.yaw_rad) < params.angularUpdate:
        return state
    return filter_update(state, inputs, params, hector, grid_params)


def _track(state: RbpfState, since: Pose2D, inputs: ScanInput, params: RbpfParams,
           hector: HectorParams, grid_params: GridParams) -> RbpfState:
    """Scan odometry between filter updates: the scan matched to the tracker's map (`since` updated).

    GMapping moves its particles by the wheels alone between updates (1 m
    apart by default). The Create's wheels turn 25 % long, and a narrow Kinect
    view seen 0.5 rad later overlaps its last map update little, so the
    update's match starts far off and can lock onto the wrong wall. Matching
    every scan to the best map (hector's tracking, the wheels as its prior)
    keeps the accumulated motion right; the filter update still samples,
    matches and weighs every particle on its own map.

    The tracker's map is the best particle's map at the last update, extended
    with the tracked scans every `map_update_distance_m` (0.4 m). Left as it
    was at the update, it goes stale within the 1 m to the next: in the
    corridor (seed 1) the scan's heading information fell twentyfold over the
    first metre, the tracker followed the Create's 1-degree heading steps
    instead, and the filter update built a 4-degree error into every
    particle's map, which no later scan could undo.
    """
    anchor = state.particles[state.best_index()].pose
    guess = anchor.compose(since)
    prior = odometry_prior(guess, inputs.odom, hector)
    # Every return, also those beyond what the map reaches: cut to hector's match_range_m, corridor seed 1
    # improved (0.144 -> 0.055 m) but seed 2 lost its heading (0.140 -> 0.261 m), which only the far side
    # walls hold through a 57-degree view.
    points = sensor_points(inputs, hector.max_range_m)
    result = match(state.track_levels, points, guess, replace(match_options(hector), iterations=params.iterations),
                   prior)
    tracked = anchor.inverse().compose(result.pose) if result.matched else since
    state = replace(state, since_update=tracked, last_match=result)
    return _extend_track_map(state, anchor, inputs, points, params, hector, grid_params) if result.matched else state


def _extend_track_map(state: RbpfState, anchor: Pose2D, inputs: ScanInput, points: FloatArray, params: RbpfParams,
                      hector: HectorParams, grid_params: GridParams) -> RbpfState:
    """The scan into the tracker's map at the tracked pose, once that moved hector's map-update distance.

    Only on distance: turning, the filter's own `angularUpdate` (0.5 rad) already refreshes the tracker's
    map three times a quarter turn. Extended every third of the view as well, the featureless room's
    tracker turned into its own newest scans and came out of each corner 3-4 degrees off (seed 1: 0.046
    -> 0.110 m), where the best particle's map had held it.
    """
    pose = anchor.compose(state.since_update)
    last = anchor.compose(state.track_anchor) if state.track_anchor is not None else anchor
    if state.track_grid is None or math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m) < hector.map_update_distance_m:
        return state
    grid = integrate_tiled(state.track_grid, inputs.scan, pose.compose(inputs.mount), grid_params, hector.max_range_m)
    levels = local_levels(grid, pose, points, hector.levels, params.linearUpdate + 0.5)
    return replace(state, track_grid=grid, track_anchor=state.since_update, track_levels=levels)


def _first_scan(inputs: ScanInput, params: RbpfParams, hector: HectorParams, grid_params: GridParams) -> RbpfState:
    origin = Pose2D(0.0, 0.0, 0.0)
    grid = integrate_tiled(TiledGrid(grid_params.resolution_m), inputs.scan, origin.compose(inputs.mount),
                           grid_params, hector.max_range_m)
    node = PathNode(inputs.scan.stamp_s, origin, None)
    particles = tuple(Particle(origin, grid, 0.0, node) for _ in range(params.particles))
    return RbpfState(particles=particles, neff=float(params.particles),
                     track_levels=_track_levels(particles[0], inputs, params, hector),
                     track_grid=grid if params.scan_odometry == "on" else None)


def filter_update(state: RbpfState, inputs: ScanInput, params: RbpfParams, hector: HectorParams,
                  grid_params: GridParams) -> RbpfState:
    rng = np.random.default_rng((params.seed, state.updates))
    points = likelihood_points(inputs, params, hector)
    # A particle's start is a random draw, not a trusted guess: no second fine-level pass from it.
    options = MatchOptions(iterations=params.iterations, residual_sigma=hector.residual_sigma, check_guess=False)
    # Particles that share a map (copies from one resampling) share its cut-out too.
    windows: dict[int, tuple[ProbabilityMap, ...]] = {}
    moved = []
    for p in state.particles:
        if id(p.grid) not in windows:
            windows[id(p.grid)] = local_levels(p.grid, p.pose.compose(state.since_update), points, hector.levels,
                                               margin_m=1.0 + math.hypot(state.since_update.x_m,
                                                                         state.since_update.y_m))
        moved.append(propose(p, state.since_update, points, windows[id(p.grid)], params, options, rng))
    log_w = [p.log_weight + lw for p, (_, lw, _) in zip(state.particles, moved, strict=True)]
    weights = normalised_weights(log_w)
    neff = effective_sample_size(weights)
    poses = [pose for pose, _, _ in moved]
    best = int(np.argmax(weights))
    parents = list(range(len(poses)))
    log_w_new = list(np.log(weights))
    resamples = state.resamples
    if neff < params.resampleThreshold * len(poses):
        parents = [int(i) for i in seeded_systematic_resample(weights, (params.seed, state.updates))]
        log_w_new = [0.0] * len(parents)
        resamples += 1
    particles = _integrate(state.particles, poses, parents, log_w_new, inputs, hector, grid_params)
    best_now = particles[int(np.argmax(log_w_new))]
    return RbpfState(particles, Pose2D(0.0, 0.0, 0.0), state.updates + 1, resamples, neff, moved[best][2],
                     _track_levels(best_now, inputs, params, hector),
                     best_now.grid if params.scan_odometry == "on" else None)


def _track_levels(particle: Particle, inputs: ScanInput, params: RbpfParams,
                  hector: HectorParams) -> tuple[ProbabilityMap, ...]:
    if params.scan_odometry != "on":
        return ()
    points = sensor_points(inputs, hector.max_range_m)
    return local_levels(particle.grid, particle.pose, points, hector.levels, params.linearUpdate + 0.5)


def likelihood_points(inputs: ScanInput, params: RbpfParams, hector: HectorParams) -> FloatArray:
    """The beams each particle matches and weighs: every (lskip + 1)-th, at most one per `beam_spacing_deg`.

    GMapping's lskip is for lasers with beams 0.25-1 degree apart; the Kinect
    pseudo-scan has 640 columns in 57 degrees (0.09 degrees), so it is thinned
    to a laser's density first. A laser scan is left as it is.
    """
    angles = np.asarray(inputs.scan.angles_rad)
    spacing = float(np.median(np.abs(np.diff(angles)))) if angles.size > 1 else 1.0
    thin = max(1, int(round(math.radians(params.beam_spacing_deg) / max(spacing, 1e-9))))
    points = sensor_points(inputs, hector.max_range_m, step=thin)
    return points[:: params.lskip + 1]


def _integrate(old: Sequence[Particle], poses: Sequence[Pose2D], parents: Sequence[int], log_w: Sequence[float],
               inputs: ScanInput, hector: HectorParams, grid_params: GridParams) -> tuple[Particle, ...]:
    """Each surviving particle's map with the scan added; copies of one parent share the new map."""
    done: dict[int, tuple[TiledGrid, PathNode]] = {}
    out = []
    for parent, lw in zip(parents, log_w, strict=True):
        if parent not in done:
            pose = poses[parent]
            grid = integrate_tiled(old[parent].grid, inputs.scan, pose.compose(inputs.mount), grid_params,
                                   hector.max_range_m)
            done[parent] = (grid, PathNode(inputs.scan.stamp_s, pose, old[parent].path))
        grid, node = done[parent]
        out.append(Particle(poses[parent], grid, float(lw), node))
    return tuple(out)


def propose(particle: Particle, since: Pose2D, points: FloatArray, levels: tuple[ProbabilityMap, ...],
            params: RbpfParams, options: MatchOptions, rng: np.random.Generator) -> tuple[Pose2D, float, MatchResult]:
    """The improved proposal for one particle: (new pose, log weight increment, match)."""
    predicted = particle.pose.compose(since)
    sigmas = np.maximum(motion_sigmas(since, params), [0.002, 0.002, 0.001])
    prior = PosePrior(predicted, _world_information(sigmas, particle.pose.yaw_rad))
    start = draw_from_motion(particle.pose, since, params, rng)
    result = match(levels, points, start, options, prior)
    if not result.matched or result.score < params.minimumScore:
        # The motion draw is the proposal: its weight is the scan's likelihood there alone.
        return start, -0.5 * _cost_at(levels, points, start, options) / params.ogain, result
    # The new pose is the proposal's mode, as GMapping takes its matcher's result: drawing around it
    # as well only adds jitter, since the particles already differ by their motion draws and maps.
    # Laplace: eta = exp(-cost / 2) sqrt(det(prior information) / det(information)); the prior's share
    # is the same for every particle, but without it a particle whose match was refused (above) and one
    # whose match was kept were weighed on different scales.
    _, logdet = np.linalg.slogdet(result.information)
    _, prior_logdet = np.linalg.slogdet(prior.information)
    return result.pose, -0.5 * result.cost / params.ogain - 0.5 * (logdet - prior_logdet), result


def _world_information(sigmas: FloatArray, yaw_rad: float) -> FloatArray:
    """The motion model's noise, given in the robot frame, as information in the world frame."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cov = rot @ np.diag(np.square(sigmas)) @ rot.T
    return np.asarray(np.linalg.inv(cov))


def _cost_at(levels: Sequence[ProbabilityMap], points: FloatArray, pose: Pose2D, options: MatchOptions) -> float:
    """The scan's match cost at a pose without moving it (for a particle whose match was refused)."""
    fixed = MatchOptions(iterations=0, residual_sigma=options.residual_sigma, min_points=0)
    return match(levels[-1:], points, pose, fixed).cost


def local_levels(grid: TiledGrid, around: Pose2D, points: FloatArray, levels: int,
                 margin_m: float = 1.0) -> tuple[ProbabilityMap, ...]:
    """The particle's map cut around the scan, at `levels` resolutions (coarse first) by max-pooling.

    Pooling keeps an occupied cell occupied at the coarse level, so the wide
    basin still points at the walls; a particle keeps only its fine map.
    """
    reach = (float(np.max(np.hypot(points[:, 0], points[:, 1]))) if points.size else 0.0) + margin_m
    fine = ProbabilityMap.of(grid.patch(around.x_m - reach, around.y_m - reach,
                                        around.x_m + reach, around.y_m + reach))
    out = [fine]
    for _ in range(levels - 1):
        out.append(_pool(out[-1]))
    return tuple(reversed(out))


def _pool(pmap: ProbabilityMap) -> ProbabilityMap:
    v = pmap.values
    rows, cols = (v.shape[0] // 2) * 2, (v.shape[1] // 2) * 2
    v = v[:rows, :cols]
    pooled = np.maximum(np.maximum(v[0::2, 0::2], v[1::2, 0::2]), np.maximum(v[0::2, 1::2], v[1::2, 1::2]))
    return ProbabilityMap(pooled, 2 * pmap.resolution_m, pmap.origin_x_m, pmap.origin_y_m)


def best_grid(state: RbpfState) -> GridMap | None:
    return state.particles[state.best_index()].grid.to_grid() if state.particles else None
