"""Wheel odometry from OI packets, as OdomDelta records in SI units.

Create 2: cumulative encoder counts 43/44 (unsigned, roll over at 65536); the
wrapped difference gives motion in both directions. Create 1: distance (19,
mm) and angle (20, degrees) since the previous read. Each reading becomes one
constant-curvature arc via OdomDelta.from_arc.
"""

from __future__ import annotations

import math

from core.records import OdomDelta

CREATE2_COUNTS_PER_REV = 508.8
CREATE2_WHEEL_DIAMETER_M = 0.072
CREATE2_M_PER_COUNT = math.pi * CREATE2_WHEEL_DIAMETER_M / CREATE2_COUNTS_PER_REV
ENCODER_MODULUS = 65536


def encoder_step(new_counts: int, old_counts: int) -> int:
    """Signed count difference across a roll-over in either direction (|step| < 32768)."""
    return ((new_counts - old_counts + 32768) & 0xFFFF) - 32768


def arc_from_wheels(left_m: float, right_m: float, wheelbase_m: float) -> tuple[float, float]:
    """(distance_m, angle_rad) of a differential drive's wheel travel."""
    return 0.5 * (left_m + right_m), (right_m - left_m) / wheelbase_m


class EncoderOdometry:
    """Create 2 encoder counts to deltas; the first reading only sets the baseline."""

    def __init__(self, wheelbase_m: float, m_per_count: float = CREATE2_M_PER_COUNT) -> None:
        self.wheelbase_m = wheelbase_m
        self.m_per_count = m_per_count
        self._last: tuple[int, int] | None = None

    def rebase(self) -> None:
        """Forget the baseline (the robot may have been power-cycled)."""
        self._last = None

    def update(self, stamp_s: float, left_counts: int, right_counts: int,
               max_step_counts: int = 32767) -> tuple[OdomDelta, float] | None:
        """(delta, path length m) since the previous reading; None for a baseline or a bad jump."""
        last, self._last = self._last, (left_counts, right_counts)
        if last is None:
            return None
        d_left = encoder_step(left_counts, last[0])
        d_right = encoder_step(right_counts, last[1])
        if abs(d_left) > max_step_counts or abs(d_right) > max_step_counts:
            return None
        distance_m, angle_rad = arc_from_wheels(d_left * self.m_per_count, d_right * self.m_per_count,
                                                self.wheelbase_m)
        return OdomDelta.from_arc(stamp_s, distance_m, angle_rad), distance_m


def distance_angle_delta(stamp_s: float, distance_mm: int, angle_deg: int) -> OdomDelta:
    """Create 1 distance / angle packets as one arc."""
    return OdomDelta.from_arc(stamp_s, distance_mm / 1000.0, math.radians(angle_deg))


class OdometryAccumulator:
    """Sums deltas into one, expressed in the robot frame where the sum started."""

    def __init__(self, stamp_s: float = 0.0) -> None:
        self._total = OdomDelta(stamp_s, 0.0, 0.0, 0.0)
        self.distance_m = 0.0  # path length travelled, signed (forward positive)

    def add(self, delta: OdomDelta, distance_m: float) -> None:
        self._total = self._total.combined(delta)
        self.distance_m += distance_m

    @property
    def total(self) -> OdomDelta:
        return self._total

    def take(self, stamp_s: float | None = None) -> OdomDelta:
        """Everything since the previous take, then start again from zero."""
        total = self._total
        if stamp_s is not None:
            total = OdomDelta(stamp_s, total.dx_m, total.dy_m, total.dyaw_rad)
        self._total = OdomDelta(total.stamp_s, 0.0, 0.0, 0.0)
        self.distance_m = 0.0
        return total
