"""`slamdesk sim-log --world W --drive D --out DIR`: a simulated CARMEN laser log with its ground truth.

Writes DIR/W.clf (ODOM + FLASER, read by `slamdesk log` like a benchmark log), DIR/W.relations
(relations between true poses, scored by `slamdesk relations`) and DIR/truth.tum (the true path at
every scan, in the world frame). See drivers/sim/carmen_log.py.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from core.records import Pose2D
from drivers.export import write_tum
from drivers.sim.carmen_log import simulate, truth_relations, write_log, write_relations
from drivers.sim.drive_script import load_drive
from drivers.sim.world import load_world


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="office", help="world name or TOML path (default: office)")
    parser.add_argument("--drive", default="tour", help="drive script name or path (default: tour)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the odometry and range noise")
    parser.add_argument("--out", type=Path, required=True, help="output folder")


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    drive = load_drive(args.drive, world.name)
    args.out.mkdir(parents=True, exist_ok=True)
    log_path = args.out / f"{world.name}.clf"
    written = write_log(log_path, simulate(world, drive, args.seed))
    relations = truth_relations(written.scan_stamps_s, written.truth)
    write_relations(args.out / f"{world.name}.relations", relations)
    poses = [Pose2D(float(x), float(y), float(t)) for x, y, t in written.truth]
    write_tum(args.out / "truth.tum", [float(s) for s in written.scan_stamps_s], poses)
    print(json.dumps({"log": str(log_path), "scans": int(len(written.scan_stamps_s)), "lines": written.lines,
                      "relations": len(relations), "path_m": round(drive.path_length_m, 2)}))
    return 0
