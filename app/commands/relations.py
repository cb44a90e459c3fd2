"""`slamdesk relations TRAJ.tum RELATIONS --out metrics.json`: the relation metric of Kuemmerle et al. 2009."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from core.relations import relation_errors
from drivers import export
from drivers.logs.relations import read_relations, read_tum


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("trajectory", type=Path, help="TUM trajectory (e.g. trajectory_est.tum of slamdesk log)")
    parser.add_argument("relations", type=Path,
                        help="relations file: 't1 t2 x y z roll pitch yaw' or 't1 t2 dx dy dyaw'")
    parser.add_argument("--out", type=Path, default=None, help="write the result as JSON here")
    parser.add_argument("--max-gap-s", type=float, default=0.5,
                        help="leave a relation unscored when a stamp is further than this from the trajectory")
    parser.add_argument("--lenient", action="store_true", help="skip and count malformed lines instead of failing")


def run(args: argparse.Namespace) -> int:
    if not math.isfinite(args.max_gap_s) or args.max_gap_s < 0:
        raise ValueError("--max-gap-s: expected a non-negative number")
    stamps, poses = read_tum(args.trajectory, args.lenient)
    relations, skipped = read_relations(args.relations, args.lenient)
    if not relations:
        raise ValueError(f"{args.relations}: no relations")
    errors = relation_errors(stamps, poses, relations, args.max_gap_s)
    result = {**errors.summary(), "skipped_lines": skipped,
              "trajectory": str(args.trajectory), "relations_file": str(args.relations)}
    if errors.translation_m.size == 0:
        raise ValueError(f"{args.trajectory}: no relation falls within the trajectory's time span")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        export.write_metrics(args.out, result)
    print(json.dumps(result))
    return 0
