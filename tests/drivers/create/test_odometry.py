"""Encoder wrap in both directions, arcs and accumulation."""

import math

import pytest

from core.records import OdomDelta
from drivers.create.odometry import (
    CREATE2_M_PER_COUNT,
    EncoderOdometry,
    OdometryAccumulator,
    distance_angle_delta,
    encoder_step,
)


@pytest.mark.parametrize(("new", "old", "step"), [
    (100, 90, 10), (90, 100, -10),
    (5, 65530, 11),       # forward across the roll-over
    (65530, 5, -11),      # backward across it (libcreate's expression gets this one wrong)
    (0, 65535, 1), (65535, 0, -1),
])
def test_encoder_step_wraps_both_ways(new: int, old: int, step: int) -> None:
    assert encoder_step(new, old) == step


def test_encoder_odometry_forward_and_backward_across_the_wrap() -> None:
    odo = EncoderOdometry(0.235)
    assert odo.update(0.0, 65500, 65500) is None  # baseline
    step = odo.update(0.1, 20, 20)
    assert step is not None
    delta, distance = step
    assert distance == pytest.approx(56 * CREATE2_M_PER_COUNT)
    assert delta.dx_m == pytest.approx(56 * CREATE2_M_PER_COUNT) and delta.dyaw_rad == 0.0
    back = odo.update(0.2, 65500, 65500)
    assert back is not None and back[1] == pytest.approx(-56 * CREATE2_M_PER_COUNT)


def test_encoder_odometry_spin_in_place() -> None:
    odo = EncoderOdometry(0.235)
    odo.update(0.0, 1000, 1000)
    step = odo.update(0.1, 900, 1100)
    assert step is not None
    assert step[0].dyaw_rad == pytest.approx(200 * CREATE2_M_PER_COUNT / 0.235)
    assert step[1] == pytest.approx(0.0)


def test_implausible_jump_is_dropped() -> None:
    odo = EncoderOdometry(0.235)
    odo.update(0.0, 0, 0)
    assert odo.update(0.015, 20000, 20000, max_step_counts=200) is None


def test_distance_angle_delta_units() -> None:
    delta = distance_angle_delta(1.0, 100, 90)
    assert delta.dyaw_rad == pytest.approx(math.pi / 2)
    assert math.hypot(delta.dx_m, delta.dy_m) == pytest.approx(0.1 * math.sin(math.pi / 4) / (math.pi / 4))


def test_accumulator_composes_and_take_restarts() -> None:
    acc = OdometryAccumulator()
    acc.add(OdomDelta.from_arc(1.0, 1.0, 0.0), 1.0)
    acc.add(OdomDelta(2.0, 0.0, 0.0, math.pi / 2), 0.0)
    acc.add(OdomDelta.from_arc(3.0, 1.0, 0.0), 1.0)
    total = acc.take(3.5)
    got = (total.stamp_s, total.dx_m, total.dy_m, total.dyaw_rad)
    assert got == pytest.approx((3.5, 1.0, 1.0, math.pi / 2))
    again = acc.take(4.0)
    assert (again.dx_m, again.dy_m, again.dyaw_rad, again.stamp_s) == (0.0, 0.0, 0.0, 4.0)
