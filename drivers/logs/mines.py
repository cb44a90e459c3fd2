"""Mines ParisTech logs (CoreSLAM / BreezySLAM exp*.dat, test_lab*.dat): wheel encoder ticks and URG-04LX scans.

One scan per line of whitespace-separated numbers, timestamp in microseconds:
- 707 tokens (exp1-exp4, test_lab2): tok 2 = left, tok 3 = right cumulative
  encoder ticks, tok 24.. = 682 ranges (BreezySLAM examples/log2png.py);
- 695 tokens (test_lab): tok 1 = left, tok 2 = minus the right ticks, 10 unused
  tokens, then the 682 ranges (CoreSLAM test/test_lab_reverse.c).
The robot (BreezySLAM mines.py): wheel radius 77 mm, half axle 165 mm, 2000
ticks per wheel turn, laser 145 mm ahead of the axle. The URG-04LX scans 240
deg, beam 0 at -120 deg (right). Ranges are mm; readings below 20 mm are the
sensor's error codes (NaN), 4000 mm and beyond is no return (+inf).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.records import OdomDelta, Pose2D, Scan, frozen_array
from drivers.logs.records import LaserMount, LogRecord
from drivers.logs.text import TextLogReader

WHEEL_RADIUS_M = 0.077
HALF_AXLE_M = 0.165
TICKS_PER_TURN = 2000
LASER_OFFSET_M = 0.145
BEAMS = 682
MAX_RANGE_M = 4.0
MIN_VALID_MM = 20.0
# tokens per line -> (left column, right column, right sign, first range column)
LAYOUTS = {707: (2, 3, 1.0, 24), 695: (1, 2, -1.0, 13)}
ANGLES = frozen_array(np.linspace(-math.radians(120.0), math.radians(120.0), BEAMS))


class MinesReader(TextLogReader):
    def __init__(self, path: Path, lenient: bool = False) -> None:
        super().__init__(path, lenient)
        self.reset()

    def reset(self) -> None:
        self._ticks: tuple[float, float] | None = None

    def parse_line(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        layout = LAYOUTS.get(len(tokens))
        if layout is None:
            raise self.error(line_no, f"expected {' or '.join(map(str, LAYOUTS))} numbers, got {len(tokens)} "
                                      "(a truncated last line? --lenient skips it)")
        left_col, right_col, right_sign, first = layout
        head = self.floats(line_no, [tokens[0], tokens[left_col], tokens[right_col]], "timestamp/encoders")
        ranges_mm = self.floats(line_no, tokens[first: first + BEAMS], "ranges")
        stamp = float(head[0]) * 1e-6
        ticks = (float(head[1]), right_sign * float(head[2]))
        out: list[LogRecord] = []
        if self._ticks is None:
            out.append(LaserMount(stamp, Pose2D(LASER_OFFSET_M, 0.0, 0.0)))
        else:
            per_tick = 2.0 * math.pi * WHEEL_RADIUS_M / TICKS_PER_TURN
            d_left = (ticks[0] - self._ticks[0]) * per_tick
            d_right = (ticks[1] - self._ticks[1]) * per_tick
            out.append(OdomDelta.from_arc(stamp, 0.5 * (d_left + d_right), (d_right - d_left) / (2 * HALF_AXLE_M)))
        self._ticks = ticks
        r = ranges_mm * 1e-3
        r[ranges_mm < MIN_VALID_MM] = np.nan
        r[ranges_mm >= MAX_RANGE_M * 1e3] = np.inf
        out.append(Scan(stamp, ANGLES, frozen_array(r), MIN_VALID_MM * 1e-3, MAX_RANGE_M))
        return out
