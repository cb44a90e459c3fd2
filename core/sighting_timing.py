"""How late a camera stamps its sightings, read off the log itself (no landmark identities needed).

A camera frame is stamped after it was taken. While the robot turns at w,
a sighting stamped tau late is seen from a heading w * tau behind the one the
filter pairs it with: the real Creates of MRCLAM Dataset1 stamp theirs about
0.25 s late (0.1 s in the MRCLAM9 log), a 0.1-0.2 rad bearing error in every
turn, and enough to make the filter refuse true sightings and map them twice.

Consecutive sightings of one object (a fraction of a second apart, close in
range and bearing) change bearing by minus the turn in between. The delay is
the shift of the odometry's heading that best explains those changes, with
the odometry's turn scale fitted along and a truncated square loss, so that
pairs of two different objects and the robot's own translation weigh little.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
PAIR_GAP_S = 0.6  # consecutive sightings at most this far apart
PAIR_RANGE_M = 0.15  # and at most this far apart in range
PAIR_BEARING_RAD = 0.35  # and in bearing
MIN_TURN_RAD = 0.02  # pairs across less turn than this say nothing about the delay
TRUNCATE_RAD = 0.05  # residuals beyond this count as this (outliers)
MIN_PAIRS = 50


def heading_track(stamps_s: Array, yaw_rate_rad_s: Array) -> tuple[Array, Array]:
    """The odometry's integrated heading at each row's time, each rate holding until the next row."""
    stamps_s, yaw_rate_rad_s = np.asarray(stamps_s, dtype=float), np.asarray(yaw_rate_rad_s, dtype=float)
    heading = np.concatenate([[0.0], np.cumsum(yaw_rate_rad_s[:-1] * np.diff(stamps_s))])
    return stamps_s, heading


def consecutive_pairs(stamps_s: Array, ranges_m: Array, bearings_rad: Array) -> NDArray[np.int64]:
    """(i, j) index pairs: sighting j is the closest later one within the pair gates of sighting i."""
    pairs = []
    n = len(stamps_s)
    for i in range(n):
        best, best_cost = -1, np.inf
        j = i + 1
        while j < n and stamps_s[j] - stamps_s[i] <= PAIR_GAP_S:
            dr, db = abs(ranges_m[j] - ranges_m[i]), abs(bearings_rad[j] - bearings_rad[i])
            cost = dr / PAIR_RANGE_M + db / PAIR_BEARING_RAD
            if stamps_s[j] > stamps_s[i] and dr < PAIR_RANGE_M and db < PAIR_BEARING_RAD and cost < best_cost:
                best, best_cost = j, cost
            j += 1
        if best >= 0:
            pairs.append((i, best))
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def delay_loss(delay_s: float, pairs: NDArray[np.int64], stamps_s: Array, bearings_rad: Array,
               odom_stamps_s: Array, odom_heading_rad: Array) -> tuple[float, float]:
    """The mean truncated squared residual of the bearing changes for one delay, and the turn scale fitted."""
    t1, t2 = stamps_s[pairs[:, 0]] - delay_s, stamps_s[pairs[:, 1]] - delay_s
    turn = np.interp(t2, odom_stamps_s, odom_heading_rad) - np.interp(t1, odom_stamps_s, odom_heading_rad)
    change = bearings_rad[pairs[:, 1]] - bearings_rad[pairs[:, 0]]
    keep = np.abs(turn) > MIN_TURN_RAD
    if keep.sum() < MIN_PAIRS:
        return np.inf, 1.0
    scale = float(-np.sum(change[keep] * turn[keep]) / np.sum(turn[keep] ** 2))
    residual = change[keep] + scale * turn[keep]
    return float(np.mean(np.minimum(residual**2, TRUNCATE_RAD**2))), scale


def estimate_delay(odom_stamps_s: Array, yaw_rate_rad_s: Array, stamps_s: Array, ranges_m: Array,
                   bearings_rad: Array, max_delay_s: float = 0.6, step_s: float = 0.01) -> float:
    """The sighting delay in [0, max_delay_s] (s) that best explains the bearing changes; 0 without evidence."""
    stamps_s, ranges_m, bearings_rad = (np.asarray(a, dtype=float) for a in (stamps_s, ranges_m, bearings_rad))
    order = np.argsort(stamps_s, kind="stable")
    stamps_s, ranges_m, bearings_rad = stamps_s[order], ranges_m[order], bearings_rad[order]
    pairs = consecutive_pairs(stamps_s, ranges_m, bearings_rad)
    if len(pairs) < MIN_PAIRS or len(odom_stamps_s) < 2:
        return 0.0
    times, heading = heading_track(odom_stamps_s, yaw_rate_rad_s)
    delays = np.arange(0.0, max_delay_s + 0.5 * step_s, step_s)
    losses = [delay_loss(float(d), pairs, stamps_s, bearings_rad, times, heading)[0] for d in delays]
    if not np.isfinite(min(losses)):
        return 0.0
    return float(delays[int(np.argmin(losses))])
