"""A landmark log (MRCLAM, Victoria Park) as a window source: batches of sightings, replayed at the log's clock.

`load_landmark_log` reads the whole log off the GUI thread and groups it the
way `slamdesk log` does (`app.commands.log._run_sightings`): the sightings
that share a stamp are one batch, observed after one predict with the
odometry since the previous batch; the odometry after the last batch is
dropped. `LandmarkLogSource` hands the worker one batch per tick
(`SightingTick`), and the worker runs it through `core.log_step.sighting_step`
with the parameters of `slamdesk log` (LANDMARK_DEFAULTS, see
`landmark_params`), so the window's trajectory is the command line's.

The surveyed landmarks (MRCLAM `Landmark_Groundtruth.dat`) are in the
dataset's world frame, the map in the robot's start frame; `surveyed_in_map`
moves them onto the map by a rigid 2D alignment of the surveyed positions to
the mapped landmarks they correspond to (by id, or under our association by
the ids most of a landmark's sightings carried), as the landmark RMSE of
`slamdesk log` aligns them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from app.commands.log import LANDMARK_DEFAULTS, sighting_batches
from app.window.log_source import NO_FRAME, NOMINAL_INTRINSICS, LogClock
from app.window.read_progress import StageReport
from app.window.records import FrameUpdate, SourceInfo
from app.window.source import SourceTick
from core.landmark_slam import robust_align_2d
from core.log_step import Labels, SightingBatch
from core.params import SlamParams
from core.records import Landmark, OdomDelta, Pose2D, frozen_array
from drivers.logs.records import LandmarkSighting, LandmarkTruth, LogRecord

ASSOCIATIONS = ("ids", "ours")
PROGRESS_BATCHES = 500
FORMATS = ("mrclam", "victoria")
NO_IDS = "has no landmark ids (Victoria Park's trees carry none): use association ours"


@dataclass(frozen=True, slots=True)
class LandmarkLogData:
    """A whole landmark log, read and grouped: its batches and the replay clock of each (s from the first)."""

    path: Path
    format: str
    robot: int | None
    association: str
    batches: tuple[SightingBatch, ...]
    times_s: tuple[float, ...]
    surveyed: tuple[LandmarkTruth, ...] = ()
    skipped_lines: int = 0
    bounds_m: tuple[float, float, float, float] = (-1.0, 1.0, -1.0, 1.0)  # x0, x1, y0, y1: the first framing
    sightings: int = 0

    @property
    def duration_s(self) -> float:
        return self.times_s[-1] if self.times_s else 0.0

    @property
    def title(self) -> str:
        """`MRCLAM_Dataset1 robot 1`, or the folder's name."""
        return f"{self.path.name} robot {self.robot}" if self.robot is not None else self.path.name


def grouped(path: Path, fmt: str, robot: int | None, association: str | None, records: Sequence[LogRecord],
            surveyed: tuple[LandmarkTruth, ...], skipped: int,
            progress: StageReport | None = None) -> LandmarkLogData:
    """The records of a landmark log as replay data; a ValueError when they cannot be replayed as asked.
    `progress` hears the fraction of the sightings grouped every `PROGRESS_BATCHES` batches."""
    total = sum(1 for r in records if isinstance(r, LandmarkSighting)) if progress is not None else 0
    batches: list[SightingBatch] = []
    done = 0
    for batch in sighting_batches(records):
        batches.append(batch)
        done += len(batch.ids)
        if progress is not None and len(batches) % PROGRESS_BATCHES == 0:
            progress(f"grouped {len(batches):,} sighting batches", done / max(1, total))
    if not batches:
        raise ValueError(f"{path}: no landmark sightings in this {fmt} log")
    has_ids = all(b.has_ids for b in batches)
    association = association or ("ids" if has_ids else "ours")
    if association not in ASSOCIATIONS:
        raise ValueError(f"unknown association {association!r} (known: {', '.join(ASSOCIATIONS)})")
    if association == "ids" and not has_ids:
        raise ValueError(f"{path}: association ids: this log {NO_IDS}")
    stamps = np.array([b.stamp_s for b in batches])
    times = np.maximum.accumulate(stamps - stamps[0])  # a clock that steps back replays without a wait
    return LandmarkLogData(path, fmt, robot, association, tuple(batches), tuple(float(t) for t in times),
                           surveyed, skipped, _bounds(batches, surveyed), sum(len(b.ids) for b in batches))


def _bounds(batches: Sequence[SightingBatch],
            surveyed: Sequence[LandmarkTruth]) -> tuple[float, float, float, float]:
    """The map's first framing, around the start (SLAM's origin): as far as the surveyed landmarks may lie
    (their spread, whichever way the robot started), else where dead reckoning goes and the sightings reach."""
    if len(surveyed) >= 2:
        xy = np.array([(t.x_m, t.y_m) for t in surveyed])
        half = 0.6 * float(np.max(np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2))) + 1.0
        return -half, half, -half, half
    pose, xs, ys = Pose2D(0.0, 0.0, 0.0), [0.0], [0.0]
    for b in batches:
        if b.odom is not None:
            pose = pose.compose(b.odom.as_pose())
            xs.append(pose.x_m)
            ys.append(pose.y_m)
    reach = float(np.percentile([r for b in batches for r in b.ranges_m], 90))
    return min(xs) - reach, max(xs) + reach, min(ys) - reach, max(ys) + reach


def landmark_params(params: SlamParams) -> SlamParams:
    """The parameters a landmark log runs with: `slamdesk log`'s LANDMARK_DEFAULTS over `params`, the EKF."""
    for assignment in LANDMARK_DEFAULTS:
        params = params.with_override(assignment)
    return params.with_value("frontend.backend", "ekf")


# --- the source ---------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SightingTick(SourceTick):
    """One batch of a landmark log: no depth image, the batch, how to associate it, the surveyed landmarks."""

    batch: SightingBatch | None = None
    association: str = "ours"
    surveyed: tuple[LandmarkTruth, ...] = ()
    last: bool = False  # the log's last batch


@dataclass(frozen=True, slots=True)
class LandmarkScore:
    """The map against the surveyed landmarks, as `slamdesk log` scores it (`landmark_rmse`), m."""

    slam_m: float  # landmark_rmse_m.slam: the SLAM landmarks after a rigid 2D alignment, id table repaired
    odom_m: float  # landmark_rmse_m.odom: the landmarks dead reckoning places
    unrepaired_m: float  # landmark_rmse_unrepaired_m.slam: with the dataset's id table as it is
    scored: int  # SLAM landmarks scored
    surveyed_seen: int  # surveyed landmarks sighted so far
    repairs: tuple[tuple[int, int], ...] = ()  # (log id, surveyed id) swaps in the dataset's id table

    @property
    def text(self) -> str:
        return f"landmark RMSE {_metres(self.slam_m)} (dead reckoning {_metres(self.odom_m)})"

    @property
    def details(self) -> str:
        repaired = ", ".join(f"{a}→{b}" for a, b in self.repairs)
        return (f"{self.scored} SLAM landmarks scored against the surveyed ones ({self.surveyed_seen} sighted) after "
                "a rigid 2D alignment, as `slamdesk log` scores them (landmark_rmse_m in metrics.json)"
                + (f"; ids repaired {repaired} (unrepaired {_metres(self.unrepaired_m)})" if repaired else ""))


def _metres(value: float) -> str:
    return f"{value:.3f} m" if math.isfinite(value) else "–"


@dataclass(frozen=True, slots=True)
class LandmarkLogUpdate(FrameUpdate):
    """A frame of a landmark log, with the surveyed landmarks placed on the map (None: not yet placeable)
    and the map's score against them (None: no surveyed landmarks, or not scored yet)."""

    surveyed_xy: NDArray[np.float64] | None = None
    score: LandmarkScore | None = None


def surveyed_in_map(landmarks: Sequence[Landmark], labels: Labels, association: str,
                    surveyed: Sequence[LandmarkTruth]) -> NDArray[np.float64] | None:
    """Every surveyed landmark in the map's frame, aligned on the mapped ones; None below two matches.

    Under our association a landmark stands for the dataset id most of its
    sightings carried, and of several landmarks standing for one id the most
    seen counts. The alignment is refitted on its inliers (robust_align_2d), so
    a swapped pair in the dataset's id table does not tilt it.
    """
    where = {t.landmark_id: (t.x_m, t.y_m) for t in surveyed}
    best: dict[int, tuple[int, tuple[float, float]]] = {}
    for lm in landmarks:
        lid, votes = lm.landmark_id, lm.observations
        if association == "ours":
            counts = labels.get(lm.landmark_id, {})
            lid, votes = max(counts.items(), key=lambda kv: kv[1]) if counts else (-1, 0)
        if lid in where and votes > best.get(lid, (-1, (0.0, 0.0)))[0]:
            best[lid] = (votes, (lm.x_m, lm.y_m))
    if len(best) < 2:
        return None
    ids = sorted(best)
    R, t = robust_align_2d(np.array([where[i] for i in ids]), np.array([best[i][1] for i in ids]))
    xy = np.array([(s.x_m, s.y_m) for s in surveyed]) @ R.T + t
    return frozen_array(xy)  # type: ignore[no-any-return]


class LandmarkLogSource(LogClock):
    """The worker's source for a loaded landmark log: one batch of simultaneous sightings a step."""

    def __init__(self, data: LandmarkLogData, start_s: float = 0.0) -> None:
        self._data = data
        super().__init__(data.times_s, data.duration_s, start_s)

    def info(self) -> SourceInfo:
        data = self._data
        skipped = f", {data.skipped_lines} bad lines skipped" if data.skipped_lines else ""
        name = (f"log {data.title} ({data.format}, {data.sightings:,} sightings in {len(data.batches):,} batches, "
                f"association {data.association}{skipped})")
        return SourceInfo(name, False, NOMINAL_INTRINSICS, None, data.duration_s)

    def tick(self, v_mps: float = 0.0, omega_radps: float = 0.0) -> SightingTick:
        """The next batch (commands are ignored: a log has no motors); EndOfLogError after the last."""
        data = self._data
        index = self.advance(data.path.name)
        batch = data.batches[index]
        odom = batch.odom if batch.odom is not None else OdomDelta(batch.stamp_s, 0.0, 0.0, 0.0)
        return SightingTick(NO_FRAME, odom, None, batch=batch, association=data.association, surveyed=data.surveyed,
                            last=index == len(data.batches) - 1)

