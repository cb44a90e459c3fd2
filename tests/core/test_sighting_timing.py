"""The sighting delay read off a log: consecutive sightings' bearing changes against the odometry's turn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.sighting_timing import consecutive_pairs, estimate_delay


def wiggling_log(delay_s: float, seed: int = 2) -> tuple[np.ndarray, ...]:
    """A robot turning back and forth in place among posts, its camera stamping frames `delay_s` late."""
    rng = np.random.default_rng(seed)
    odom_t = np.arange(0.0, 120.0, 0.02)
    rate = 0.8 * np.sin(2 * math.pi * odom_t / 7.0) + 0.3 * np.sin(2 * math.pi * odom_t / 2.3)
    heading = np.concatenate([[0.0], np.cumsum(rate[:-1] * 0.02)])
    posts = np.array([[3.0, 0.5], [2.0, -2.0], [-1.0, 3.0], [-3.0, -1.0], [0.5, 4.0]])
    stamps, ranges, bearings = [], [], []
    for t in np.arange(0.3, 119.0, 0.25):
        yaw = np.interp(t, odom_t, heading)
        for x, y in posts:
            b = math.remainder(math.atan2(y, x) - yaw, 2 * math.pi)
            if abs(b) < 0.5:
                stamps.append(t + delay_s)
                ranges.append(math.hypot(x, y) + rng.normal(0, 0.03))
                bearings.append(b + rng.normal(0, 0.01))
    return odom_t, rate, np.array(stamps), np.array(ranges), np.array(bearings)


@pytest.mark.parametrize("delay_s", [0.0, 0.1, 0.25])
def test_the_delay_is_found(delay_s: float) -> None:
    odom_t, rate, stamps, ranges, bearings = wiggling_log(delay_s)
    assert estimate_delay(odom_t, rate, stamps, ranges, bearings) == pytest.approx(delay_s, abs=0.02)


def test_a_wrong_turn_scale_does_not_move_the_delay() -> None:
    odom_t, rate, stamps, ranges, bearings = wiggling_log(0.2)
    assert estimate_delay(odom_t, 1.6 * rate, stamps, ranges, bearings) == pytest.approx(0.2, abs=0.02)


def test_no_evidence_means_no_delay() -> None:
    odom_t, rate, stamps, ranges, bearings = wiggling_log(0.3)
    assert estimate_delay(odom_t, np.zeros_like(rate), stamps, ranges, bearings) == 0.0  # never turns
    assert estimate_delay(odom_t, rate, stamps[:20], ranges[:20], bearings[:20]) == 0.0  # too few pairs


def test_pairs_join_the_nearest_later_sighting_only() -> None:
    stamps = np.array([0.0, 0.2, 0.2, 1.5])
    ranges = np.array([2.0, 2.05, 3.0, 2.0])
    bearings = np.array([0.1, 0.12, 0.1, 0.1])
    assert consecutive_pairs(stamps, ranges, bearings).tolist() == [[0, 1]]
