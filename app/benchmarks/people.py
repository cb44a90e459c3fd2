"""Person segmentation timing at 640x480: people_segment_ms, the median over frames of the lab loop drive."""

from __future__ import annotations

import time

import numpy as np

from core.people import PeopleModel, PeopleParams, segment_people
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.world import load_world


def run(frames: int = 150, warmup: int = 60) -> dict[str, float]:
    """Render the frames first, then time only the segmentation (with a warmed-up background model)."""
    lab = SimLab(load_world("lab"), seed=1)
    script = load_drive("loop")
    ticks = [lab.tick(*script.command_at(i * FRAME_DT_S)) for i in range(warmup + frames)]
    lab.close()
    params = PeopleParams()
    height = lab.kinect.model.height_m
    model = PeopleModel()
    times: list[float] = []
    for i, tick in enumerate(ticks):
        start = time.perf_counter()
        model, _ = segment_people(model, tick.frame.depth_mm, lab.intrinsics, tick.truth.pose, height,
                                  tick.frame.stamp_s, params)
        if i >= warmup:
            times.append(1e3 * (time.perf_counter() - start))
    return {"people_segment_ms": round(float(np.median(times)), 3)}
