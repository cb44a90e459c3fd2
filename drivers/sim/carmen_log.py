"""A simulated CARMEN laser log with its ground truth, so the scan backends can be scored like a benchmark.

The benchmark logs (Radish, Freiburg: Intel, ACES, FR079, ...) come with relations between poses
but never with a true path, and they are few. This writes logs of the same kind from any world
and drive script, with the truth kept:
- ODOM lines at 20 Hz: the simulated Create's wheel odometry with its encoder errors
  (drivers/sim/kinematics.py), starting at the world's start pose;
- FLASER lines at `scan_hz`: a SICK LMS-like scanner, 180 beams over 180 degrees at 1 degree
  from -90 (GMapping's reading of a 180-beam FLASER), no return as 81.91 m as the SICK writes it;
- the true path (one pose per scan) and relations between true poses in the layout of
  Kuemmerle et al. 2009: each keyframe to the next two (local accuracy), and pairs that revisit a
  place after a long absence (global consistency), as the published relation files have.
drivers/logs/carmen.py reads the log back like any other.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from core.records import OdomDelta, Pose2D, Scan
from core.relations import Relation, relative_poses
from drivers.sim.drive_script import DriveScript
from drivers.sim.kinematics import CREATE2_WHEELBASE_M, OdometryErrorProfile, SimRobotBody
from drivers.sim.laser import SimLaserModel, render_scan
from drivers.sim.world import World

ODOM_DT_S = 0.05
NO_RETURN_M = 81.91  # what a SICK LMS in 80 m mode writes for a beam that hit nothing
LOG_EPOCH_S = 1.0e9  # logs carry wall-clock stamps; relations are keyed on them


def sick_lms() -> SimLaserModel:
    """180 beams, 1 degree apart from -90 degrees, facing forward at 0.30 m (above the low boxes)."""
    return SimLaserModel(first_step=-90, last_step=89, steps_per_rev=360, range_min_m=0.0, range_max_m=80.0,
                         noise_m=0.01, noise_fraction=0.002, scan_hz=10.0, mount_yaw_rad=0.0)


@dataclass(frozen=True, slots=True)
class LogLine:
    """One message of the simulated log: odometry alone, or a scan with the odometry at its time."""

    stamp_s: float
    odom: Pose2D  # cumulative wheel odometry, in the odometry's own frame
    truth: Pose2D  # world frame
    scan: Scan | None = None


def simulate(world: World, drive: DriveScript, seed: int, laser: SimLaserModel | None = None,
             profile: OdometryErrorProfile | None = None) -> Iterator[LogLine]:
    """The drive in the world, one line per odometry tick; every `1 / scan_hz` a line carries a scan."""
    laser = laser or sick_lms()
    body_rng, laser_rng = np.random.default_rng(seed).spawn(2)
    body = SimRobotBody(world, world.start, body_rng, profile, wheelbase_m=CREATE2_WHEELBASE_M)
    odom = world.start
    left, right = body.measured_left_m, body.measured_right_m
    ticks = math.ceil(drive.duration_s / ODOM_DT_S) + 1
    scan_every = max(1, round(1.0 / (laser.scan_hz * ODOM_DT_S)))
    for tick in range(ticks):
        t = tick * ODOM_DT_S
        if tick:
            body.set_twist(*drive.command_at(t - ODOM_DT_S))
            for _ in range(3):
                body.step(ODOM_DT_S / 3)
            d_left, d_right = body.measured_left_m - left, body.measured_right_m - right
            left, right = body.measured_left_m, body.measured_right_m
            odom = odom.compose(OdomDelta.from_arc(t, 0.5 * (d_left + d_right),
                                                   (d_right - d_left) / CREATE2_WHEELBASE_M).as_pose())
        scan = render_scan(world, body.pose, t, laser, laser_rng) if tick % scan_every == 0 else None
        yield LogLine(LOG_EPOCH_S + t, odom, body.pose, scan)


def odom_line(line: LogLine) -> str:
    o = line.odom
    return f"ODOM {o.x_m:.6f} {o.y_m:.6f} {o.yaw_rad:.6f} 0 0 0 {line.stamp_s:.6f} sim {line.stamp_s:.6f}"


def flaser_line(line: LogLine) -> str:
    assert line.scan is not None
    ranges = np.asarray(line.scan.ranges_m)
    written = np.where(np.isfinite(ranges) & (ranges > 0), np.minimum(ranges, NO_RETURN_M), NO_RETURN_M)
    o = line.odom
    pose = f"{o.x_m:.6f} {o.y_m:.6f} {o.yaw_rad:.6f}"
    values = " ".join(f"{r:.3f}" for r in written)
    return f"FLASER {len(written)} {values} {pose} {pose} {line.stamp_s:.6f} sim {line.stamp_s:.6f}"


@dataclass(frozen=True, slots=True)
class SimulatedLog:
    scan_stamps_s: NDArray[np.float64]
    truth: NDArray[np.float64]  # (N, 3) world-frame true pose at each scan
    lines: int


def write_log(path: Path, lines: Iterator[LogLine]) -> SimulatedLog:
    """The CARMEN log at `path`; returns the stamps and true poses of its scans."""
    stamps: list[float] = []
    truth: list[tuple[float, float, float]] = []
    count = 0
    with Path(path).open("w", encoding="utf-8") as f:
        f.write("# simulated by slamdesk sim-log: ODOM and FLASER (180 beams, 1 deg from -90 deg)\n")
        for line in lines:
            f.write(odom_line(line) + "\n")
            count += 1
            if line.scan is not None:
                f.write(flaser_line(line) + "\n")
                stamps.append(line.stamp_s)
                truth.append((line.truth.x_m, line.truth.y_m, line.truth.yaw_rad))
                count += 1
    return SimulatedLog(np.array(stamps), np.array(truth).reshape(-1, 3), count)


def keyframes(truth: NDArray[np.float64], step_m: float = 0.5, step_rad: float = 0.5) -> NDArray[np.intp]:
    """Indices of poses at least `step_m` or `step_rad` from the previous keyframe."""
    keep = [0]
    for i in range(1, len(truth)):
        last = truth[keep[-1]]
        turned = abs(math.remainder(truth[i, 2] - last[2], 2 * math.pi))
        if math.hypot(*(truth[i, :2] - last[:2])) >= step_m or turned >= step_rad:
            keep.append(i)
    return np.array(keep, dtype=np.intp)


def truth_relations(stamps_s: NDArray[np.float64], truth: NDArray[np.float64], revisit_after_s: float = 60.0,
                    revisit_within_m: float = 1.5, revisit_within_rad: float = 1.0) -> list[Relation]:
    """Relations between true poses: each keyframe to the next two, and one per keyframe to a place seen long ago."""
    k = keyframes(truth)
    pairs = [(a, b) for n, a in enumerate(k) for b in k[n + 1:n + 3]]
    for n, b in enumerate(k):
        earlier = k[:n][stamps_s[k[:n]] < stamps_s[b] - revisit_after_s]
        if earlier.size == 0:
            continue
        d = np.hypot(*(truth[earlier, :2] - truth[b, :2]).T)
        turn = np.abs(np.mod(truth[earlier, 2] - truth[b, 2] + math.pi, 2 * math.pi) - math.pi)
        close = earlier[(d <= revisit_within_m) & (turn <= revisit_within_rad)]
        if close.size:
            pairs.append((int(close[0]), int(b)))
    a_idx = np.array([a for a, _ in pairs], dtype=np.intp)
    b_idx = np.array([b for _, b in pairs], dtype=np.intp)
    rel = relative_poses(truth[a_idx], truth[b_idx])
    return [Relation(float(stamps_s[a]), float(stamps_s[b]), float(r[0]), float(r[1]), float(r[2]))
            for a, b, r in zip(a_idx, b_idx, rel, strict=True)]


def write_relations(path: Path, relations: list[Relation]) -> None:
    """The Freiburg benchmark layout: `t1 t2 x y z roll pitch yaw`."""
    with Path(path).open("w", encoding="utf-8") as f:
        for r in relations:
            f.write(f"{r.t1_s:.6f} {r.t2_s:.6f} {r.dx_m:.6f} {r.dy_m:.6f} 0 0 0 {r.dyaw_rad:.6f}\n")
