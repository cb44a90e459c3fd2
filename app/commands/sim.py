"""`slamdesk sim`: headless mapping in the simulator, measured against ground truth."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from app.commands.common import add_param_arguments, build_params
from app.headless import BACKENDS, run_sim, summarise, with_backend, write_outputs
from core.params import SCAN_SOURCES, SlamParams
from core.scan_select import needs_laser
from drivers.sim.drive_script import load_drive
from drivers.sim.lab import LinkFactory, SimLab, SimTick
from drivers.sim.laser import SimLaserModel
from drivers.sim.world import World, load_world

if TYPE_CHECKING:
    from drivers.session import SessionRecorder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="lab", help="world name in resources/worlds or a .toml path")
    parser.add_argument("--drive", default="loop", help="drive script name in resources/drives or a .toml path")
    parser.add_argument("--seconds", type=float, default=None, help="simulated seconds (default: the script's length)")
    parser.add_argument("--seed", type=int, default=1, help="random seed for sensor and odometry noise")
    parser.add_argument("--backend", default="ekf", help=f"SLAM backend ({', '.join(BACKENDS)}; default ekf)")
    add_param_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("runs/sim"), help="output directory")
    parser.add_argument("--direct", action="store_true",
                        help="read the simulated encoders in-process instead of over the serial OI link (tests)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--people", choices=("auto", "sdk", "segment", "off"), default=None,
                        help="how people are found: the simulator's player index (sdk), depth-only segmentation "
                             "(segment, scored against the index in metrics.json), or not at all")
    parser.add_argument("--scan", choices=SCAN_SOURCES, default=None,
                        help="what the grid and scan-matching backends see: the Kinect's pseudo-scan, the laser "
                             "(mounts the default simulated 270 deg laser, facing backwards at 0.30 m), or both "
                             "merged (seed 004); default: the parameter frontend.scan (kinect)")
    parser.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                        help="also record the session (an existing file is an error)")


def run(args: argparse.Namespace) -> int:
    params = with_backend(build_params(args), args.backend)
    if args.people is not None:
        params = params.with_value("people.method", args.people)
    if args.scan is not None:
        params = params.with_value("frontend.scan", args.scan)
    world = load_world(args.world)
    script = load_drive(args.drive, world.name)
    seconds = script.duration_s + 1.0 if args.seconds is None else args.seconds
    if not math.isfinite(seconds) or seconds <= 0:
        raise ValueError(f"--seconds: expected a positive number, got {seconds}")
    lab = SimLab(world, args.seed, link_factory=None if args.direct else _serial_link_factory(),
                 laser=sim_laser(params))
    progress = None if args.quiet or not sys.stderr.isatty() else _progress_bar
    start = time.perf_counter()
    recorder = _recorder(args, world, script.name, params, lab) if args.record is not None else None
    on_tick = None
    if recorder is not None:
        def on_tick(tick: SimTick, v: float, omega: float) -> None:
            recorder.record_cmd_vel(tick.frame.stamp_s, v, omega)
            if tick.laser is not None:  # before its frame, so a replay hands it to that frame
                recorder.record_scan(tick.laser)
            recorder.record_frame(tick.frame, tick.odom, None, tick.truth)
    try:
        record, state = run_sim(lab, script, seconds, params, progress, on_tick=on_tick)
    finally:
        lab.close()
        if recorder is not None:
            recorder.close()
    wall = time.perf_counter() - start
    summary = summarise(record, state, wall, {
        "world": world.name, "drive": script.name, "seed": args.seed, "backend": args.backend,
        "seconds": seconds, "scan": params.frontend.scan, "path_length_m": round(script.path_length_m, 3),
        "link": "direct" if args.direct else "serial",
        "bump_frames": lab.bump_frames,
        "record_dropped_frames": recorder.dropped_frames if recorder is not None else 0,
    }, world.spike_truth_xy_m)
    write_outputs(args.out, record, state, summary)
    if progress is not None:
        print(file=sys.stderr)
    print(json.dumps({k: summary[k] for k in ("frames", "ate_rmse_m", "heading_err_pct", "landmarks", "nees_mean")}))
    return 0


def _recorder(args: argparse.Namespace, world: World, drive: str, params: SlamParams, lab: SimLab) -> SessionRecorder:
    from drivers.session import SessionRecorder

    return SessionRecorder(args.record, source=f"simulated {world.name} (seed {args.seed})",
                           app_version=app_version(), params=params, intrinsics=lab.intrinsics,
                           truth_landmarks_xy_m=world.spike_truth_xy_m,
                           metadata={"world": world.name, "drive": drive, "seed": args.seed, "backend": args.backend})


def sim_laser(params: SlamParams) -> SimLaserModel | None:
    """The default simulated laser at the parameters' laser mount when `frontend.scan` needs one, else None."""
    if not needs_laser(params.frontend.scan):
        return None
    p = params.laser
    return replace(SimLaserModel(), mount_x_m=p.mount_x_m, mount_y_m=p.mount_y_m, mount_yaw_rad=p.mount_yaw_rad)


def app_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("slamdesk")
    except PackageNotFoundError:  # running from a source tree that was not installed
        return "unknown"


def _serial_link_factory() -> LinkFactory:
    from drivers.sim.serial_link import SerialLink

    return SerialLink


def _progress_bar(done: int, total: int) -> None:
    width = 40
    filled = width * done // total
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} frames", end="", file=sys.stderr)
