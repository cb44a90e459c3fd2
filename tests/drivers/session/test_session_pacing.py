"""Replay pacing on a fake clock, and the tick()-style replay source."""

from __future__ import annotations

from typing import Any

import pytest

from drivers.session import EndOfSessionError, ReplayClock, SessionSource, paced


class FakeClock:
    def __init__(self) -> None:
        self.now_s = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now_s += seconds


def test_clock_runs_at_its_speed_pauses_and_seeks() -> None:
    fake = FakeClock()
    clock = ReplayClock(speed=2.0, now=fake)
    clock.seek(10.0)
    fake.now_s += 1.0
    assert clock.position_s() == pytest.approx(12.0)
    assert clock.due_in_s(14.0) == pytest.approx(1.0)
    clock.pause()
    fake.now_s += 5.0
    assert clock.position_s() == pytest.approx(12.0) and clock.due_in_s(13.0) == float("inf")
    clock.resume()
    clock.set_speed(0.5)
    fake.now_s += 2.0
    assert clock.position_s() == pytest.approx(13.0)
    clock.seek(1.0)
    assert clock.due_in_s(0.5) < 0  # behind: due at once
    with pytest.raises(ValueError, match="positive"):
        clock.set_speed(0.0)


def test_paced_yields_frames_when_they_fall_due(sim_session: Any) -> None:
    fake = FakeClock()
    clock = ReplayClock(speed=4.0, now=fake)
    source = SessionSource(sim_session.path)
    frames = [source.tick() for _ in range(9)]
    source.close()
    times = []
    for item in paced(frames, clock, sleep=fake.sleep):
        times.append(fake.now_s)
        assert item.frame.stamp_s <= clock.position_s() + 1e-9
    span = frames[-1].frame.stamp_s - frames[0].frame.stamp_s
    assert times[-1] - times[0] == pytest.approx(span / 4.0, abs=1e-6)
    assert max(fake.slept) <= 0.1


def test_source_ticks_seeks_and_ends(sim_session: Any) -> None:
    source = SessionSource(sim_session.path)
    try:
        assert source.frame_dt_s == pytest.approx(1 / 30, abs=1e-6)
        first = source.tick(0.3, 0.0)  # the command is ignored: a recording cannot be steered
        assert first.seq == 0 and first.frame.stamp_s == sim_session.ticks[0].frame.stamp_s
        source.seek(1.5)
        later = source.tick()
        assert later.frame.stamp_s >= source.reader.start_stamp_s + 1.5 - 1e-9
        count = 1
        with pytest.raises(EndOfSessionError):
            while True:
                source.tick()
                count += 1
        assert later.seq + count == len(sim_session.ticks)
    finally:
        source.close()
