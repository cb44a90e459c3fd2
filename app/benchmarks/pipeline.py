"""Per-stage pipeline timings at 640x480 with a realistic map, and the simulator's render time."""

from __future__ import annotations

import math
import time

import numpy as np

from core.params import SlamParams
from core.pipeline import SlamState, StepInputs, step
from drivers.sim.lab import SimLab
from drivers.sim.world import load_world

STAGES = ("blank_ms", "slice_ms", "spikes_ms", "ransac_ms", "associate_ms", "ekf_ms", "band_ms", "grid_update_ms",
          "pipeline_ms")


def _spikes_only_ms(lab_seed: int, frames: int) -> float:
    """Issue 2's figure: the ekf-spikes pipeline without lines or grid, at 30+ landmarks."""
    params = SlamParams().with_value("frontend.landmarks", "spikes").with_value("frontend.grid", "off")
    lab = SimLab(load_world("lab"), seed=lab_seed)
    state = SlamState()
    times: list[float] = []
    for index in range(3000):
        tick = lab.tick(0.0, 0.5)
        state, result = step(state, StepInputs(tick.frame, tick.odom, lab.intrinsics), params)
        if state.filter.landmark_count >= 30:
            times.append(result.timings_ms["pipeline_ms"])
            if len(times) >= frames:
                break
        elif index > 2000:
            break
    lab.close()
    return round(float(np.median(times)), 3) if times else math.nan


def run(min_landmarks: int = 30, frames: int = 150) -> dict[str, float]:
    """Map the lab by turning in place until `min_landmarks` are in the state, then time `frames` steps."""
    lab = SimLab(load_world("lab"), seed=1)
    params = SlamParams()
    state = SlamState()
    omega = 0.5
    warmup = 0
    while state.filter.landmark_count < min_landmarks and warmup < 3000:
        tick = lab.tick(0.0, omega)
        state, _ = step(state, StepInputs(tick.frame, tick.odom, lab.intrinsics), params)
        warmup += 1
    timings: dict[str, list[float]] = {name: [] for name in STAGES}
    render_ms: list[float] = []
    for _ in range(frames):
        tick = lab.tick(0.0, omega)
        start = time.perf_counter()
        lab.kinect.render(lab.link.body.pose, lab.time_s)
        render_ms.append(1e3 * (time.perf_counter() - start))
        state, result = step(state, StepInputs(tick.frame, tick.odom, lab.intrinsics), params)
        for name in STAGES:
            timings[name].append(result.timings_ms.get(name, math.nan))
    lab.close()
    out = {name: round(float(np.median(values)), 3) for name, values in timings.items()}
    out["sim_render_ms"] = round(float(np.median(render_ms)), 3)
    out["landmarks"] = state.filter.landmark_count
    out["pipeline_spikes_only_ms"] = _spikes_only_ms(lab_seed=1, frames=frames)
    return out
