"""A recording killed with SIGKILL leaves a file that opens and replays up to its last whole chunk."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from drivers.session import open_session
from drivers.session.mcap_reader import McapReader
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.world import load_world

ROOT = Path(__file__).resolve().parents[3]
RECORD = """
import sys
from core.params import SlamParams
from drivers.session import SessionRecorder
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.world import load_world

lab = SimLab(load_world("lab"), 4)
script = load_drive("square")
recorder = SessionRecorder(sys.argv[1], source="simulated lab (seed 4)", app_version="test", params=SlamParams(),
                           intrinsics=lab.intrinsics, chunk_bytes=1 << 20)
for index in range(30 * 120):  # far longer than the test waits: it is killed long before the end
    v, omega = script.command_at(index * FRAME_DT_S)
    tick = lab.tick(v, omega)
    recorder.record_frame(tick.frame, tick.odom, None, tick.truth)
recorder.close()
"""


def chunks_on_disk(path: Path) -> int:
    if not path.exists() or path.stat().st_size == 0:
        return 0
    try:
        reader = McapReader(path)
    except ValueError:
        return 0  # the header is not on disk yet
    try:
        return len(reader.chunks)
    finally:
        reader.close()


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="SIGKILL is POSIX only")
def test_a_killed_recording_replays_up_to_its_last_chunk(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    process = subprocess.Popen([sys.executable, "-c", RECORD, str(path)], cwd=ROOT, env=env)
    try:
        deadline = time.monotonic() + 90.0
        while chunks_on_disk(path) < 8:
            assert process.poll() is None, "the recorder exited before it was killed"
            assert time.monotonic() < deadline, "the recording did not grow past 8 chunks in time"
            time.sleep(0.05)
        process.send_signal(signal.SIGKILL)
        assert process.wait(timeout=30) == -signal.SIGKILL
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()

    with open_session(path) as session:
        assert not session.complete
        assert session.source == "simulated lab (seed 4)"
        frames = list(session.frames())
    assert len(frames) >= 8
    assert [f.seq for f in frames] == list(range(len(frames)))
    # The same seed replays the same simulation: every frame read back is the one that was recorded.
    lab = SimLab(load_world("lab"), 4)
    script = load_drive("square")
    for index, item in enumerate(frames):
        tick = lab.tick(*script.command_at(index * FRAME_DT_S))
        assert item.odom == tick.odom and item.frame.stamp_s == tick.frame.stamp_s
        if index % 5 == 0:
            np.testing.assert_array_equal(item.frame.depth_mm, tick.frame.depth_mm)
    lab.close()
