"""Session test fixtures: a short simulator recording, and tiny synthetic sessions with many chunks."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from core.params import SlamParams
from core.records import DepthFrame, Intrinsics, OdomDelta, Pose2D, Truth
from drivers.session import SessionRecorder
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab, SimTick
from drivers.sim.world import load_world

TINY = Intrinsics(32, 24, 30.0, 30.0, 15.5, 11.5)


@dataclass(frozen=True)
class Recorded:
    path: Path
    ticks: list[SimTick]


def record_sim(path: Path, seconds: float, seed: int = 3, **recorder_args: object) -> list[SimTick]:
    world = load_world("lab")
    lab = SimLab(world, seed)
    script = load_drive("square")
    ticks = []
    with SessionRecorder(path, source=f"simulated lab (seed {seed})", app_version="test", params=SlamParams(),
                         intrinsics=lab.intrinsics, truth_landmarks_xy_m=world.spike_truth_xy_m,
                         metadata={"world": "lab", "seed": seed}, **recorder_args) as recorder:  # type: ignore[arg-type]
        for index in range(round(seconds / FRAME_DT_S)):
            v, omega = script.command_at(index * FRAME_DT_S)
            tick = lab.tick(v, omega)
            recorder.record_cmd_vel(tick.frame.stamp_s, v, omega)
            recorder.record_frame(tick.frame, tick.odom, None, tick.truth)
            ticks.append(tick)
    lab.close()
    return ticks


def tiny_frames(count: int, seed: int = 0) -> list[tuple[DepthFrame, OdomDelta, Truth]]:
    """Seeded random 32x24 frames with player bits, odometry with full float64 mantissas, and a truth."""
    rng = np.random.default_rng(seed)
    out = []
    for index in range(count):
        stamp = 0.1 + index / 30.0 + 1e-13 * index  # stamps that nanoseconds cannot hold exactly
        raw = (rng.integers(400, 5000, (24, 32)) << 3 | rng.integers(0, 7, (24, 32))).astype(np.uint16)
        odom = OdomDelta(stamp, *rng.normal(0.0, 0.01, 3))
        truth = Truth(stamp, Pose2D(*rng.normal(0.0, 1.0, 3)), ((float(index), 1.5),) if index % 2 else ())
        out.append((DepthFrame.from_sdk(stamp, raw), odom, truth))
    return out


def record_tiny(path: Path, count: int = 40, chunk_bytes: int = 4096) -> list[tuple[DepthFrame, OdomDelta, Truth]]:
    """A tiny session with a chunk every couple of frames, for damage tests."""
    frames = tiny_frames(count)
    with SessionRecorder(path, source="synthetic", app_version="test", params=SlamParams(), intrinsics=TINY,
                         chunk_bytes=chunk_bytes) as recorder:
        for frame, odom, truth in frames:
            recorder.record_frame(frame, odom, None, truth)
    return frames


TinyFrames = Callable[..., list[tuple[DepthFrame, OdomDelta, Truth]]]


@pytest.fixture(scope="session")
def sim_session(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    """Two simulated seconds of the lab (60 frames of 640x480), recorded once for all tests that only read."""
    path = tmp_path_factory.mktemp("sim") / "lab.mcap"
    return Recorded(path, record_sim(path, 2.0))


@pytest.fixture
def tiny_session(tmp_path: Path) -> tuple[Path, list[tuple[DepthFrame, OdomDelta, Truth]]]:
    path = tmp_path / "tiny.mcap"
    return path, record_tiny(path)


@pytest.fixture
def make_tiny_frames() -> TinyFrames:
    return tiny_frames


@pytest.fixture
def tiny_intrinsics() -> Intrinsics:
    return TINY


@pytest.fixture(scope="session")
def tiny_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The bytes of a 16-frame tiny session, for tests that damage copies of it."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.mcap"
    record_tiny(path, count=16)
    return path.read_bytes()
