"""The DP-SLAM log (loop5.log, Eliazar & Parr): `Odometry x y theta` and `Laser 181 r_0 .. r_180` lines.

The odometry pose is cumulative (m, rad); each laser line is synchronous with
the odometry line before it. Beams run from -90 to +90 deg in 1 deg steps.
The log has no clock, so the stamp of both records is the scan's index
(seconds = scans). Readings at or beyond 8.18 m are the SICK's no-return value
(8.183-8.191 m) and become +inf.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.records import Pose2D, Scan, frozen_array
from drivers.logs.records import LaserMount, LogRecord, odom_between
from drivers.logs.text import TextLogReader

MAX_RANGE_M = 8.18


class DpSlamReader(TextLogReader):
    def __init__(self, path: Path, lenient: bool = False) -> None:
        super().__init__(path, lenient)
        self.reset()

    def reset(self) -> None:
        self._odom: Pose2D | None = None
        self._scans = 0
        self._angles: dict[int, np.ndarray] = {}

    def parse_line(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        kind = tokens[0].upper()
        stamp = float(self._scans)
        if kind == "ODOMETRY":
            if len(tokens) != 4:
                raise self.error(line_no, f"Odometry: expected x y theta, got {len(tokens) - 1} fields")
            v = self.floats(line_no, tokens[1:], "Odometry")
            pose = Pose2D(float(v[0]), float(v[1]), float(v[2]))
            previous, self._odom = self._odom, pose
            if previous is None:
                return [LaserMount(stamp, Pose2D(0.0, 0.0, 0.0))]
            return [odom_between(stamp, previous, pose)]
        if kind == "LASER":
            if len(tokens) < 2 or not tokens[1].isdigit() or len(tokens) != 2 + int(tokens[1]):
                raise self.error(line_no, "Laser: expected a count n and n ranges")
            n = int(tokens[1])
            if self._odom is None:
                raise self.error(line_no, "Laser before any Odometry line")
            r = self.floats(line_no, tokens[2:], "Laser")
            r[r <= 0.0] = np.nan
            r[r >= MAX_RANGE_M] = np.inf
            if n not in self._angles:
                self._angles[n] = frozen_array(np.linspace(-0.5 * math.pi, 0.5 * math.pi, n))
            self._scans += 1
            return [Scan(stamp, self._angles[n], frozen_array(r), 0.0, MAX_RANGE_M)]
        raise self.error(line_no, f"unknown line type {tokens[0]!r} (expected Odometry or Laser)")
