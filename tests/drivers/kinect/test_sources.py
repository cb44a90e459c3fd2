"""The source interface: lifecycle, the simulator and replay adapters, the stall watchdog, backend choice."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest

from core.records import DepthFrame, Intrinsics, Pose2D
from drivers.kinect import (
    BACKENDS,
    EndOfStream,
    FreenectSource,
    KinectError,
    KinectSource,
    KinectStalled,
    OpenNI2Source,
    ReplayKinectSource,
    SimKinectSource,
    StallWatchdog,
    hardware_source,
    strip_player_index,
)
from drivers.sim.kinect import SimKinect
from drivers.sim.world import load_world

TINY = Intrinsics(8, 6, 10.0, 10.0, 3.5, 2.5)


def tiny_frames(count: int, player: bool = True) -> list[DepthFrame]:
    return [DepthFrame(0.1 * i, np.full((6, 8), 1000 + i, dtype=np.uint16),
                       np.ones((6, 8), dtype=np.uint8) if player else None) for i in range(count)]


def test_lifecycle_is_checked() -> None:
    source = ReplayKinectSource(tiny_frames(2), TINY, has_player_index=True)
    with pytest.raises(KinectError, match="not open"):
        source.read()
    with source:
        assert source.is_open
        with pytest.raises(KinectError, match="already open"):
            source.open()
    assert not source.is_open
    source.close()  # twice is fine


def test_replay_delivers_every_frame_then_ends() -> None:
    frames = tiny_frames(4)
    with ReplayKinectSource(frames, TINY, has_player_index=True) as source:
        assert [f.stamp_s for f in source.frames()] == [f.stamp_s for f in frames]
        with pytest.raises(EndOfStream):
            source.read()


def test_replay_can_hide_the_player_index_and_checks_sizes() -> None:
    with ReplayKinectSource(tiny_frames(2), TINY, has_player_index=True, hide_player_index=True) as source:
        assert not source.has_player_index
        assert all(f.player_index is None for f in source.frames())
    wrong = Intrinsics(16, 12, 10.0, 10.0, 7.5, 5.5)
    with ReplayKinectSource(tiny_frames(1), wrong, True) as source, pytest.raises(ValueError, match="expected"):
        source.read()


def test_sim_source_renders_at_the_provided_pose_and_can_hide_people() -> None:
    world = load_world("lab")
    clock = {"t": 1.0}

    def pose_at() -> tuple[float, Pose2D]:
        clock["t"] += 1.0 / 30.0
        return clock["t"], world.start

    with SimKinectSource(SimKinect(world, np.random.default_rng(3)), pose_at) as shown:
        assert shown.has_player_index
        frame = shown.read()
    assert frame.player_index is not None and frame.player_index.max() >= 1  # a person is in view at the start
    assert frame.depth_mm.shape == (480, 640) and frame.stamp_s == pytest.approx(1.0 + 1 / 30)
    clock["t"] = 1.0
    with SimKinectSource(SimKinect(world, np.random.default_rng(3)), pose_at, hide_player_index=True) as hidden:
        assert not hidden.has_player_index
        same = hidden.read()
    assert same.player_index is None
    np.testing.assert_array_equal(same.depth_mm, frame.depth_mm)  # same seed, same pose: same depth
    assert strip_player_index(frame).player_index is None and strip_player_index(same) is same


class _Blocking(KinectSource):
    """Delivers `count` frames, then blocks in read() until released: an unplugged camera."""

    name = "blocking"

    def __init__(self, count: int) -> None:
        super().__init__()
        self.count = count
        self.release = threading.Event()
        self.reads = 0

    @property
    def intrinsics(self) -> Intrinsics:
        return TINY

    @property
    def has_player_index(self) -> bool:
        return False

    def _open(self) -> None:
        pass

    def _close(self) -> None:
        self.release.set()

    def _read(self, timeout_s: float | None) -> DepthFrame:
        self.reads += 1
        if self.reads > self.count:
            self.release.wait()
            raise EndOfStream("released")
        return tiny_frames(1, player=False)[0]


def test_watchdog_turns_a_silent_source_into_a_stalled_error_within_a_second() -> None:
    inner = _Blocking(count=3)
    watched = StallWatchdog(inner, stall_s=0.3).open()
    try:
        for _ in range(3):
            watched.read()
        start = time.monotonic()
        with pytest.raises(KinectStalled, match="no depth frame for 0.3 s"):
            watched.read()
        assert time.monotonic() - start < 1.0
    finally:
        inner.release.set()
        watched.close()


def test_watchdog_passes_a_replay_on_without_dropping_frames() -> None:
    frames = tiny_frames(20)
    with StallWatchdog(ReplayKinectSource(frames, TINY, True), stall_s=2.0) as watched:
        assert watched.has_player_index and watched.intrinsics == TINY
        got = [f.stamp_s for f in watched.frames()]
    assert got == [f.stamp_s for f in frames]


def test_backends_by_name() -> None:
    assert BACKENDS == ("sim", "freenect", "openni2")
    assert isinstance(hardware_source("freenect"), FreenectSource)
    assert isinstance(hardware_source("openni2"), OpenNI2Source)
    with pytest.raises(ValueError, match="unknown Kinect backend 'kinect2'"):
        hardware_source("kinect2")


def test_hardware_sources_do_not_import_their_libraries_until_opened(fakes: Any) -> None:
    import sys

    hardware_source("freenect")
    hardware_source("openni2")
    assert "freenect" not in sys.modules and "openni" not in sys.modules
