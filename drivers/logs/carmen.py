"""CARMEN logs (the Radish / Freiburg benchmark .clf files), plain or .bz2.

Messages read: PARAM (laser offset, field of view, resolution, maximum range),
ODOM, FLASER and ROBOTLASER1. Every message ends with `ipc_timestamp
ipc_hostname logger_timestamp`; the ipc_timestamp is the stamp of every record,
because the published ground-truth relations are keyed on it.

Odometry: ODOM carries the cumulative odometry pose, and so do the laser
messages (FLASER `odom_x odom_y odom_theta`, ROBOTLASER1 `robot_pose`). Each of
them becomes an `OdomDelta` from the previous cumulative pose, so the dead
reckoning at every scan is exactly the pose the log gives for it. FLASER's
first pose (`x y theta`) may be a corrected laser pose, so it is never used.

FLASER beams: the log gives only their count. As GMapping and CARMEN read
them, they start at -90 deg; the step is PARAM laser_front_laser_resolution if
the log sets it, else 180 deg / n for even n and 180 deg / (n - 1) for odd n
(180, 181 beams: 1 deg; 360, 361: 0.5 deg). Readings at or beyond the maximum
range (PARAM robot_front_laser_max, else 80 m: the SICK reports 81.83-81.91 for
no return) become +inf and non-positive readings NaN (REP 117).
Other messages (SYNC, TRUEPOS, RLASER, RAWLASER*, GPS ...) are ignored.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from core.records import Pose2D, Scan, frozen_array
from drivers.logs.records import LaserMount, LogRecord, odom_between
from drivers.logs.text import TextLogReader

log = logging.getLogger(__name__)

DEFAULT_MAX_RANGE_M = 80.0
TRAILER = 3  # ipc_timestamp ipc_hostname logger_timestamp
ROBOTLASER_HEADER = 8  # laser_type start_angle fov angular_res max_range accuracy remission_mode num_readings

MOUNT_PARAMS = ("robot_frontlaser_offset", "robot_frontlaser_side_offset", "robot_frontlaser_angular_offset")
BEAM_PARAMS = ("laser_front_laser_fov", "laser_front_laser_resolution")
NUMERIC_PARAMS = frozenset(MOUNT_PARAMS + BEAM_PARAMS + ("robot_front_laser_max",))


def beam_angles(n: int, fov_rad: float | None = None, step_rad: float | None = None) -> NDArray[np.float64]:
    """FLASER beam angles (see the module docstring), increasing from the right (-y) to the left (+y)."""
    fov = math.pi if fov_rad is None else fov_rad
    if step_rad is None:
        step_rad = fov / n if n % 2 == 0 else fov / max(n - 1, 1)
    return -0.5 * fov + step_rad * np.arange(n, dtype=np.float64)


def make_scan(stamp_s: float, angles: NDArray[np.float64], ranges: NDArray[np.float64], max_range_m: float) -> Scan:
    r = ranges.astype(np.float64, copy=True)
    r[r <= 0.0] = np.nan
    r[r >= max_range_m] = np.inf
    return Scan(stamp_s, frozen_array(angles), frozen_array(r), 0.0, max_range_m)


class CarmenReader(TextLogReader):
    """`with CarmenReader(path) as log: for record in log.messages(): ...`"""

    def __init__(self, path: Path, lenient: bool = False) -> None:
        super().__init__(path, lenient)
        self.reset()

    def reset(self) -> None:
        self._odom: Pose2D | None = None
        self._params: dict[str, str] = {}
        self._mount: Pose2D | None = None
        self._angles: dict[int, NDArray[np.float64]] = {}
        self.ignored: dict[str, int] = {}

    def parse_line(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        kind = tokens[0]
        if kind == "ODOM":
            return self._odom_message(line_no, tokens)
        if kind == "FLASER":
            return self._flaser(line_no, tokens)
        if kind == "ROBOTLASER1":
            return self._robotlaser(line_no, tokens)
        if kind == "PARAM":
            return self._param(line_no, tokens)
        self.ignored[kind] = self.ignored.get(kind, 0) + 1
        return []

    def _stamp(self, line_no: int, tokens: list[str]) -> float:
        return float(self.floats(line_no, [tokens[-TRAILER]], "ipc_timestamp")[0])

    def _param(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        # PARAM name value [ipc_timestamp host logger_timestamp]; some logs (intel) give only `host 0`.
        if len(tokens) < 3:
            raise self.error(line_no, f"PARAM: expected a name and a value, got {len(tokens) - 1} fields")
        name, value = tokens[1], tokens[2]
        if name in NUMERIC_PARAMS:  # checked here, so that reading it later cannot fail
            self.floats(line_no, [value], name)
        self._params[name] = value
        if name in BEAM_PARAMS:
            self._angles.clear()
        if name in MOUNT_PARAMS:
            mount = Pose2D(*(self._param_float(p, 0.0) for p in MOUNT_PARAMS))
            if mount != self._mount:
                self._mount = mount
                stamp = self._stamp(line_no, tokens) if len(tokens) >= 6 else 0.0
                return [LaserMount(stamp, mount)]
        return []

    def _param_float(self, name: str, default: float) -> float:
        text = self._params.get(name)
        return default if text is None else float(text)

    def _odom_to(self, stamp_s: float, pose: Pose2D) -> list[LogRecord]:
        previous, self._odom = self._odom, pose
        return [] if previous is None else [odom_between(stamp_s, previous, pose)]

    def _odom_message(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        # ODOM x y theta tv rv accel + trailer
        if len(tokens) != 7 + TRAILER:
            raise self.error(line_no, f"ODOM: expected {6 + TRAILER} fields, got {len(tokens) - 1}")
        v = self.floats(line_no, tokens[1:4], "ODOM pose")
        return self._odom_to(self._stamp(line_no, tokens), Pose2D(float(v[0]), float(v[1]), float(v[2])))

    def _flaser(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        # FLASER n r_1..r_n x y theta odom_x odom_y odom_theta + trailer
        if len(tokens) < 2:
            raise self.error(line_no, "FLASER: missing the number of readings")
        try:
            n = int(tokens[1])
        except ValueError as error:
            raise self.error(line_no, f"FLASER: bad number of readings {tokens[1]!r}") from error
        expected = 2 + n + 6 + TRAILER
        if n <= 0 or len(tokens) != expected:
            raise self.error(line_no, f"FLASER: {n} readings need {expected - 1} fields, got {len(tokens) - 1}")
        values = self.floats(line_no, tokens[2: 2 + n + 6], "FLASER")
        stamp = self._stamp(line_no, tokens)
        odom = values[n + 3: n + 6]
        out = self._odom_to(stamp, Pose2D(float(odom[0]), float(odom[1]), float(odom[2])))
        if self._mount is None:  # a scan needs a mount before it; without PARAM the laser is at the centre
            self._mount = Pose2D(0.0, 0.0, 0.0)
            out.append(LaserMount(stamp, self._mount))
        max_range = self._param_float("robot_front_laser_max", DEFAULT_MAX_RANGE_M)
        out.append(make_scan(stamp, self._flaser_angles(n), values[:n], max_range))
        return out

    def _flaser_angles(self, n: int) -> NDArray[np.float64]:
        if n not in self._angles:
            fov = self._params.get("laser_front_laser_fov")
            res = self._params.get("laser_front_laser_resolution")
            self._angles[n] = frozen_array(beam_angles(
                n, math.radians(float(fov)) if fov else None, math.radians(float(res)) if res else None))
        return self._angles[n]

    def _robotlaser(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        # ROBOTLASER1 header(8) r_1..r_n m rem_1..rem_m laser_pose(3) robot_pose(3) tv rv fwd side turn + trailer
        if len(tokens) < 1 + ROBOTLASER_HEADER:
            raise self.error(line_no, "ROBOTLASER1: truncated header")
        header = self.floats(line_no, tokens[2: 1 + ROBOTLASER_HEADER], "ROBOTLASER1 header")
        start, _fov, res, max_range = (float(v) for v in header[:4])
        try:
            n = int(tokens[ROBOTLASER_HEADER])
            m = int(tokens[ROBOTLASER_HEADER + 1 + n]) if n >= 0 and len(tokens) > ROBOTLASER_HEADER + 1 + n else -1
        except ValueError as error:
            raise self.error(line_no, f"ROBOTLASER1: bad reading count: {error}") from error
        expected = 1 + ROBOTLASER_HEADER + n + 1 + m + 6 + 5 + TRAILER
        if n <= 0 or m < 0 or len(tokens) != expected:
            raise self.error(line_no, f"ROBOTLASER1: {n} readings and {m} remissions need {expected - 1} fields, "
                                      f"got {len(tokens) - 1}")
        ranges = self.floats(line_no, tokens[1 + ROBOTLASER_HEADER: 1 + ROBOTLASER_HEADER + n], "ROBOTLASER1 ranges")
        p0 = 1 + ROBOTLASER_HEADER + n + 1 + m
        poses = self.floats(line_no, tokens[p0: p0 + 6], "ROBOTLASER1 poses")
        stamp = self._stamp(line_no, tokens)
        laser = Pose2D(float(poses[0]), float(poses[1]), float(poses[2]))
        robot = Pose2D(float(poses[3]), float(poses[4]), float(poses[5]))
        out = self._odom_to(stamp, robot)
        mount = laser.relative_to(robot)
        mount = Pose2D(round(mount.x_m, 4), round(mount.y_m, 4), round(mount.yaw_rad, 5))  # print precision
        if mount != self._mount:
            self._mount = mount
            out.append(LaserMount(stamp, mount))
        angles = start + res * np.arange(n, dtype=np.float64)
        out.append(make_scan(stamp, angles, ranges, max_range))
        return out
