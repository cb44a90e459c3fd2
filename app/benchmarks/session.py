"""Session recording and replay: frames dropped at 30 Hz, file size per minute, replay speed.

Recording runs the simulated lab at camera rate (30 Hz, paced by the wall
clock) into a SessionRecorder with its default queue, as a live session does.
The replay reads that file back through `run_stream` as `slamdesk replay` does.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from app.headless import FrameInput, run_stream, with_backend
from core.params import SlamParams
from drivers.prefetch import prefetched
from drivers.session import SessionRecorder, open_session
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.world import load_world


def run(seconds: float = 10.0) -> dict[str, float]:
    with tempfile.TemporaryDirectory(prefix="slamdesk-bench-") as folder:
        path = Path(folder) / "bench.mcap"
        recorded = _record(path, seconds)
        results = dict(recorded)
        results.update(_replay(path, SlamParams(), "replay_realtime_factor"))
        spikes = with_backend(SlamParams(), "ekf-spikes").with_value("frontend.grid", "off")
        results.update(_replay(path, spikes, "replay_realtime_factor_spikes"))
        results.update(_decode(path))
    return results


def _record(path: Path, seconds: float) -> dict[str, float]:
    world = load_world("lab")
    lab = SimLab(world, seed=1)
    script = load_drive("loop")
    frames = round(seconds / FRAME_DT_S)
    with SessionRecorder(path, source="bench: simulated lab", app_version="bench", params=SlamParams(),
                         intrinsics=lab.intrinsics) as recorder:
        start = time.perf_counter()
        for index in range(frames):
            v, omega = script.command_at(index * FRAME_DT_S)
            tick = lab.tick(v, omega)
            recorder.record_cmd_vel(tick.frame.stamp_s, v, omega)
            recorder.record_frame(tick.frame, tick.odom, None, tick.truth)
            due = start + (index + 1) * FRAME_DT_S  # camera rate: wait for the next frame's slot
            while (left := due - time.perf_counter()) > 0:
                time.sleep(left)
        dropped = recorder.dropped_frames
    lab.close()
    minutes = frames * FRAME_DT_S / 60.0
    return {
        "record_drop_pct": round(100.0 * dropped / frames, 3),
        "session_mb_per_min": round(path.stat().st_size / 1e6 / minutes, 1),
        "record_achieved_hz": round(frames / (time.perf_counter() - start), 1),
    }


def _replay(path: Path, params: SlamParams, name: str) -> dict[str, float]:
    with open_session(path) as session:
        start = time.perf_counter()
        inputs = (FrameInput(f.frame, f.odom, f.intrinsics, f.truth) for f in session.frames())
        record, _ = run_stream(prefetched(inputs), params)
        wall = time.perf_counter() - start
    return {name: round(len(record.stamps_s) * FRAME_DT_S / wall, 2)}


def _decode(path: Path) -> dict[str, float]:
    """Reading alone (chunks, CDR, depth unpacking), without the pipeline; CPU time too, for a busy machine."""
    with open_session(path) as session:
        start, cpu = time.perf_counter(), time.process_time()
        frames = sum(1 for _ in session.frames())
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"replay_decode_ms": round(1e3 * wall / frames, 3), "replay_decode_cpu_ms": round(1e3 * cpu / frames, 3),
            "replay_decode_realtime_factor": round(frames * FRAME_DT_S / wall, 1)}
