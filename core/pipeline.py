"""One SLAM step: the seven steps of seed 000 as a pure function of state, inputs and parameters.

1. move: the odometry delta since the last frame predicts the pose (EKF predict);
2. observe: blank people and bad data, take the slice;
3. detect: spike landmarks;
4. associate: with the mapped landmarks, through the predicted pose;
5. estimate the motion: one EKF update with every associated observation;
6. correct the new landmarks with the corrected pose: tentative ones are
   placed from it, and become EKF landmarks once seen often enough (seed 002);
7. add them to the map and repeat.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from core import ekf
from core.association import associate, gate_radius
from core.depth import Blanked, SlicePoints, blank, slice_row
from core.params import SlamParams
from core.records import DepthFrame, Intrinsics, Landmark, OdomDelta, Pose2D, frozen_array
from core.spikes import Spikes, spikes


@dataclass(frozen=True, slots=True)
class LandmarkMeta:
    landmark_id: int
    sightings: int
    last_seen_travel_m: float
    last_seen_turn_deg: float

@dataclass(frozen=True, slots=True)
class Tentative:
    """A landmark candidate kept outside the filter until seen `min_sightings` times."""

    x_m: float
    y_m: float
    sightings: int
    last_frame: int

@dataclass(frozen=True, slots=True)
class SlamState:
    filter: ekf.EkfState = field(default_factory=ekf.initial_state)
    meta: tuple[LandmarkMeta, ...] = ()
    tentative: tuple[Tentative, ...] = ()
    frame_index: int = 0
    travel_m: float = 0.0  # odometer: total distance driven
    turn_deg: float = 0.0  # odometer: total absolute turn
    odom_pose: Pose2D = Pose2D(0.0, 0.0, 0.0)  # dead reckoning alone, for comparison
    next_id: int = 0

    @property
    def pose(self) -> Pose2D:
        x = self.filter.x
        return Pose2D(float(x[0]), float(x[1]), float(x[2]))

@dataclass(frozen=True, slots=True)
class StepInputs:
    frame: DepthFrame
    odom: OdomDelta
    intrinsics: Intrinsics

@dataclass(frozen=True, slots=True)
class ObservationView:
    """What the map draws for one spike: where it landed, its gate, what it matched."""

    x_m: float
    y_m: float
    radius_m: float
    landmark_id: int  # -1 when it matched no mapped landmark

@dataclass(frozen=True, slots=True)
class StepResult:
    """Everything the window draws for one frame."""

    stamp_s: float
    frame_index: int
    blanked: Blanked
    slice: SlicePoints
    spikes: Spikes
    observations: tuple[ObservationView, ...]
    pose: Pose2D
    pose_cov: NDArray[np.float64]
    odom_pose: Pose2D
    landmarks: tuple[Landmark, ...]
    nis: float
    nis_dof: int
    timings_ms: dict[str, float]

def step(state: SlamState, inputs: StepInputs, params: SlamParams) -> tuple[SlamState, StepResult]:
    clock = _Clock()
    odom = inputs.odom
    # 1. move
    predicted = ekf.predict(state.filter, odom, params.ekf)
    travel = state.travel_m + math.hypot(odom.dx_m, odom.dy_m)
    turn = state.turn_deg + abs(math.degrees(odom.dyaw_rad))
    odom_pose = state.odom_pose.compose(odom.as_pose())
    clock.lap("ekf_ms")
    # 2. observe
    blanked = blank(inputs.frame)
    clock.lap("blank_ms")
    sliced = slice_row(blanked, inputs.intrinsics, params.depth)
    clock.lap("slice_ms")
    # 3. detect
    found = spikes(sliced, params.spikes)
    clock.lap("spikes_ms")
    # 4. associate through the predicted pose
    ranges, bearings = found.range_m, found.bearing_rad
    world_xy = _to_world(predicted.x[:3], ranges, bearings)
    since_m = np.array([travel - m.last_seen_travel_m for m in state.meta])
    since_deg = np.array([turn - m.last_seen_turn_deg for m in state.meta])
    matches = associate(predicted, world_xy, ranges, bearings, since_m, since_deg,
                        params.association, params.ekf)
    clock.lap("associate_ms")
    # 5. estimate the motion
    matched = [i for i, a in enumerate(matches) if a.landmark >= 0]
    measured = np.stack([ranges[matched], bearings[matched]], axis=1) if matched else np.zeros((0, 2))
    corrected, diagnostics = ekf.update(predicted, [matches[i].landmark for i in matched], measured, params.ekf)
    meta = list(state.meta)
    for i in matched:
        j = matches[i].landmark
        meta[j] = LandmarkMeta(meta[j].landmark_id, meta[j].sightings + 1, travel, turn)
    clock.lap("ekf_ms")
    # 6-7. place new observations with the corrected pose, promote the steady ones
    unmatched = [i for i, a in enumerate(matches) if a.landmark < 0]
    new_state = _grow_map(
        replace(state, filter=corrected, meta=tuple(meta), frame_index=state.frame_index + 1,
                travel_m=travel, turn_deg=turn, odom_pose=odom_pose),
        ranges[unmatched], bearings[unmatched], params,
    )
    clock.lap("ekf_ms")
    views = tuple(
        ObservationView(float(world_xy[i, 0]), float(world_xy[i, 1]), a.radius_m,
                        state.meta[a.landmark].landmark_id if a.landmark >= 0 else -1)
        for i, a in enumerate(matches)
    )
    result = StepResult(
        stamp_s=inputs.frame.stamp_s, frame_index=state.frame_index, blanked=blanked, slice=sliced,
        spikes=found, observations=views, pose=new_state.pose,
        pose_cov=frozen_array(new_state.filter.P[:3, :3].copy()), odom_pose=odom_pose,
        landmarks=landmarks_of(new_state), nis=diagnostics.nis, nis_dof=diagnostics.dof,
        timings_ms=clock.laps,
    )
    return new_state, result

def _grow_map(state: SlamState, ranges: NDArray[np.float64], bearings: NDArray[np.float64],
              params: SlamParams) -> SlamState:
    """Match unassociated spikes to tentative landmarks; promote those seen often enough."""
    p = params.association
    pose = state.filter.x[:3]
    world = _to_world(pose, ranges, bearings)
    tentative = [t for t in state.tentative if state.frame_index - t.last_frame <= p.tentative_ttl_frames]
    filt, meta, next_id = state.filter, list(state.meta), state.next_id
    radius = float(gate_radius(0.0, 0.0, p))
    for (wx, wy), r, b in zip(world, ranges, bearings, strict=True):
        distances = [math.hypot(t.x_m - wx, t.y_m - wy) for t in tentative]
        j = int(np.argmin(distances)) if distances else -1
        if j >= 0 and distances[j] <= radius:
            t = tentative[j]
            n = t.sightings + 1
            if n >= p.min_sightings:
                filt = ekf.augment(filt, float(r), float(b), params.ekf)
                meta.append(LandmarkMeta(next_id, n, state.travel_m, state.turn_deg))
                next_id += 1
                del tentative[j]
            else:  # running mean keeps the candidate where it is really seen
                tentative[j] = Tentative(t.x_m + (wx - t.x_m) / n, t.y_m + (wy - t.y_m) / n, n, state.frame_index)
        elif p.min_sightings <= 1:
            filt = ekf.augment(filt, float(r), float(b), params.ekf)
            meta.append(LandmarkMeta(next_id, 1, state.travel_m, state.turn_deg))
            next_id += 1
        else:
            tentative.append(Tentative(float(wx), float(wy), 1, state.frame_index))
    return replace(state, filter=filt, meta=tuple(meta), tentative=tuple(tentative), next_id=next_id)

def _to_world(pose: NDArray[np.float64], ranges: NDArray[np.float64],
              bearings: NDArray[np.float64]) -> NDArray[np.float64]:
    angle = pose[2] + bearings
    return np.stack([pose[0] + ranges * np.cos(angle), pose[1] + ranges * np.sin(angle)], axis=1)

def landmarks_of(state: SlamState) -> tuple[Landmark, ...]:
    P = state.filter.P
    out = []
    for i, m in enumerate(state.meta):
        a = 3 + 2 * i
        x, y = state.filter.landmark_xy(i)
        out.append(Landmark(m.landmark_id, x, y, float(P[a, a]), float(P[a, a + 1]), float(P[a + 1, a + 1]),
                            m.sightings))
    return tuple(out)

class _Clock:
    """Accumulates wall time per stage; diagnostics are returned as data, never printed."""

    def __init__(self) -> None:
        self.laps: dict[str, float] = {}
        self._start = self._last = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.laps[name] = self.laps.get(name, 0.0) + 1e3 * (now - self._last)
        self.laps["pipeline_ms"] = 1e3 * (now - self._start)
        self._last = now

