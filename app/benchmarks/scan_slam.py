"""Scan-matching backends: hector scans per second and rbpf update time on the Kinect pseudo-scan,
and both on the Mines ParisTech laser logs (BreezySLAM's yardstick: ~400 scans/s full, ~1,350 cropped)."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from core import hector, rbpf
from core.depth import band_scan, blank
from core.params import SlamParams
from core.records import OdomDelta, Scan
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import FRAME_DT_S, SimLab
from drivers.sim.world import load_world

MINES_LOG = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "breezyslam-mines" / "exp2.dat"


def pseudo_scans(frames: int, seconds_in_s: float = 8.0) -> list[tuple[Scan, OdomDelta]]:
    """640-beam band pseudo-scans from the lab's loop drive, started a few seconds in."""
    world = load_world("lab")
    lab = SimLab(world, seed=1)
    script = load_drive("loop", world.name)
    params = SlamParams()
    out = []
    for index in range(int(seconds_in_s / FRAME_DT_S) + frames):
        tick = lab.tick(*script.command_at(index * FRAME_DT_S))
        scan = band_scan(blank(tick.frame), lab.intrinsics, params.depth, params.spikes.min_range_m,
                         params.spikes.max_range_m)
        out.append((scan, tick.odom))
    lab.close()
    return out


def hector_rate(scans: list[tuple[Scan, OdomDelta]], params: SlamParams, warmup: int) -> float:
    state = hector.initial_state(params.hector, params.grid)
    for scan, odom in scans[:warmup]:
        state = hector.step(state, hector.ScanInput(scan, odom), params.hector, params.grid)
    start = time.perf_counter()
    for scan, odom in scans[warmup:]:
        state = hector.step(state, hector.ScanInput(scan, odom), params.hector, params.grid)
    return (len(scans) - warmup) / (time.perf_counter() - start)


def rbpf_update_ms(scans: list[tuple[Scan, OdomDelta]], params: SlamParams, warmup: int) -> float:
    """Median time of a full filter update (every particle matched, weighed, its map updated)."""
    every_scan = replace(params.rbpf, linearUpdate=0.0, angularUpdate=0.0)
    state = rbpf.RbpfState()
    times = []
    for index, (scan, odom) in enumerate(scans):
        start = time.perf_counter()
        state = rbpf.step(state, hector.ScanInput(scan, odom), every_scan, params.hector, params.grid)
        if index >= warmup:
            times.append(1e3 * (time.perf_counter() - start))
    return float(np.median(times))


def mines_rates() -> dict[str, float]:
    """The scan backends on the Mines exp2 log: full scan and a Kinect-like crop (57 deg, 0.6-6 m)."""
    if not MINES_LOG.exists():
        return {}
    from drivers.logs.crop import crop_scan
    from drivers.logs.detect import open_log

    reader = open_log(MINES_LOG, "auto", None, False)
    with reader:  # type: ignore[attr-defined]
        records = list(reader.messages())
    params = SlamParams().with_value("grid.beam_step", 1)
    out = {}
    for name, crop in (("full", None), ("crop", (57.0, (0.6, 6.0)))):
        scans: list[tuple[Scan, OdomDelta]] = []
        odom = None
        for record in records:
            if isinstance(record, OdomDelta):
                odom = record if odom is None else odom.combined(record)
            elif isinstance(record, Scan):
                scan = crop_scan(record, crop[0], crop[1]) if crop else record
                scans.append((scan, odom or OdomDelta(scan.stamp_s, 0.0, 0.0, 0.0)))
                odom = None
        out[f"hector_mines_{name}_scans_per_s"] = round(hector_rate(scans, params, warmup=1), 1)
        for backend in ("rbpf", "graph"):
            out[f"{backend}_mines_{name}_scans_per_s"] = round(backend_rate(scans, params, backend), 1)
    return out


def backend_rate(scans: list[tuple[Scan, OdomDelta]], params: SlamParams, backend: str) -> float:
    """Scans per second of a whole log run through a backend, as `slamdesk log` runs it (first scan excluded)."""
    from core.scan_pipeline import backend_step

    params = params.with_value("frontend.backend", backend)
    state = backend_step(None, hector.ScanInput(*scans[0]), params)
    start = time.perf_counter()
    for scan, odom in scans[1:]:
        state = backend_step(state, hector.ScanInput(scan, odom), params)
    return (len(scans) - 1) / (time.perf_counter() - start)


def run() -> dict[str, float]:
    scans = pseudo_scans(frames=200)
    params = SlamParams()
    warmup = len(scans) - 200
    results = {
        "hector_scans_per_s": round(hector_rate(scans, params, warmup), 1),
        "rbpf_update_ms": round(rbpf_update_ms(scans[-60:], params, warmup=5), 2),
    }
    results.update(mines_rates())
    return results
