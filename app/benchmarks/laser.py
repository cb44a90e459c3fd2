"""Benchmark: the merged Kinect + laser scan (640 + 769 beams) and the SCIP 2.0 parser on URG scans."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from core.records import Scan, frozen_array
from core.scan_merge import merge_scans
from drivers.laser import scip
from drivers.laser.sim_urg import encode_ranges
from drivers.sim.laser import SimLaserModel, render_scan
from drivers.sim.world import load_world

REPEATS = 200
SCANS = 200


def _inputs(rng: np.random.Generator) -> tuple[Scan, Scan]:
    world = load_world("lab")
    laser = render_scan(world, world.start, 0.0, SimLaserModel(), rng)
    angles = np.arctan((np.arange(640) - 319.5) / 571.0)
    ranges = rng.uniform(0.8, 4.0, 640)
    ranges[rng.random(640) < 0.05] = np.inf
    return Scan(0.0, frozen_array(angles), frozen_array(ranges), 0.8, 4.0), laser


def _urg_stream(laser: Scan) -> list[bytes]:
    """SCAN scan replies as the simulated URG encodes them, cut into serial-read-sized pieces."""
    payload = encode_ranges(np.asarray(laser.ranges_m))
    blocks = []
    for i in range(SCANS):
        stamp = scip.with_checksum(scip.encode(100 * i, 4)) + scip.LF
        blocks.append(b"MD0000076801000\n" + scip.status_line("99") + stamp + scip.encode_data_lines(payload) + b"\n")
    return blocks


def run() -> dict[str, float]:
    rng = np.random.default_rng(0)
    kinect, laser = _inputs(rng)
    for _ in range(10):
        merge_scans(kinect, laser, bin_rad=math.radians(0.352))
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        merge_scans(kinect, laser, bin_rad=math.radians(0.352))
        times.append(time.perf_counter() - start)
    parser = scip.ScipParser()
    per_scan = []
    for block in _urg_stream(laser):
        start = time.perf_counter()
        for i in range(0, len(block), 512):
            parser.feed(block[i:i + 512])
        per_scan.append(time.perf_counter() - start)
    if parser.replies != SCANS:
        raise RuntimeError(f"URG parser benchmark: {parser.replies} of {SCANS} scans parsed")
    return {"merge_ms": round(1e3 * statistics.median(times), 3),
            "urg_parse_us": round(1e6 * statistics.median(per_scan), 1)}
