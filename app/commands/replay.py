"""`slamdesk replay FILE.mcap`: a recorded session through the pipeline, with its recorded parameters.

The outputs are those of `slamdesk sim`. `--params` / `--param` re-tune the run
on the same data; without them the parameters recorded in the session are used,
so a replay of a simulator recording repeats the live run's figures.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.commands.common import add_param_arguments, build_params
from app.headless import FrameInput, run_stream, summarise, with_backend, write_outputs
from core.params import SCAN_SOURCES, SlamParams
from core.scan_select import needs_laser
from drivers.prefetch import prefetched
from drivers.session import SessionDamagedError, SessionReader, open_session, topics

SUMMARY_KEYS = ("frames", "ate_rmse_m", "heading_err_pct", "landmarks", "nees_mean")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("session", type=Path, help="session file (.mcap) recorded by SlamDesk")
    parser.add_argument("--out", type=Path, default=Path("runs/replay"), help="output directory")
    add_param_arguments(parser, "the parameters recorded in the session")
    parser.add_argument("--backend", default=None, help="SLAM backend (default: the one recorded in the session)")
    parser.add_argument("--scan", choices=SCAN_SOURCES, default=None,
                        help="what the grid and scan-matching backends see: the Kinect's pseudo-scan, the laser "
                             "scans on /scan, or both merged (default: the one recorded in the session)")
    parser.add_argument("--start", type=float, default=0.0, metavar="SECONDS",
                        help="start this many seconds into the session")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def replay_params(args: argparse.Namespace, session: SessionReader) -> SlamParams:
    params = build_params(args, session.params)
    if args.backend is not None:
        params = with_backend(params, args.backend)
    if args.scan is not None:
        params = params.with_value("frontend.scan", args.scan)
    if needs_laser(params.frontend.scan) and not session.has_scans():
        raise ValueError(f"{args.session}: --scan {params.frontend.scan} needs laser scans on {topics.SCAN.name}; "
                         "this session has none (use --scan kinect)")
    return params


def run(args: argparse.Namespace) -> int:
    with open_session(args.session) as session:
        params = replay_params(args, session)
        seen = _Seen()
        total = _frame_total(session) if args.start <= 0 else None
        show = not args.quiet and sys.stderr.isatty()
        progress = _progress_bar(total is not None) if show else None
        start = time.perf_counter()
        # With no override the replay repeats the live run: each recorded change applies from its frame on.
        follow = params == session.params and args.start <= 0
        inputs = _inputs(session, args.start, seen, follow)
        record, state = run_stream(prefetched(inputs), params, total, progress)
        wall = time.perf_counter() - start
        if progress is not None:
            print(file=sys.stderr)
        summary = summarise(record, state, wall, _extra(args, session, params, seen), session.truth_landmarks_xy_m)
        write_outputs(args.out, record, state, summary)
        print(json.dumps({k: summary[k] for k in SUMMARY_KEYS}))
        if seen.param_changes_s and not follow:
            # The overrides (or a seek) replace the recorded sets: the live run's figures may differ.
            times = ", ".join(f"{t:.2f} s" for t in seen.param_changes_s[:5])
            print(f"slamdesk: warning: {args.session}: the operator changed parameters during the recording (at "
                  f"{times}); this replay used one set throughout", file=sys.stderr)
        if seen.damage is not None:
            raise ValueError(f"{seen.damage} (replayed the {summary['frames']} frames before it; "
                             f"outputs in {args.out})")
        if not session.complete:
            reason = f": {session.damage}" if session.damage else ""
            print(f"slamdesk: warning: {args.session}: unfinished recording{reason}; replayed the "
                  f"{summary['frames']} frames up to its last whole chunk", file=sys.stderr)
    return 0


@dataclass
class _Seen:
    """What the frame stream met on the way: a damaged chunk (which ends it), parameter changes."""

    damage: SessionDamagedError | None = None
    param_changes_s: list[float] = field(default_factory=list)


def _inputs(session: SessionReader, start_s: float, seen: _Seen, follow: bool) -> Iterator[FrameInput]:
    try:
        for item in session.frames(start_s):
            if item.params is not None:
                seen.param_changes_s.append(item.frame.stamp_s - session.start_stamp_s)
            yield FrameInput(item.frame, item.odom, item.intrinsics, item.truth, item.laser,
                             item.params if follow else None)
    except SessionDamagedError as error:
        seen.damage = error


def _frame_total(session: SessionReader) -> int | None:
    """Frames with a depth image, from the file's statistics (None when it has none: no scan for a bar)."""
    if not session.complete:
        return None
    counts = {t.name: t.count for t in session.topics()}
    return counts.get(topics.DEPTH.name)


def _extra(args: argparse.Namespace, session: SessionReader, params: SlamParams, seen: _Seen) -> dict[str, Any]:
    recorded = session.metadata
    extra: dict[str, Any] = {k: v for k, v in recorded.items() if isinstance(v, str | int | float | bool)}
    extra.update({
        "session": str(args.session), "source": session.source, "recorded_with": session.app_version,
        "params": "recorded" if params == session.params else "overridden",
        "overrides": list(args.param) + ([f"--params {args.params}"] if args.params else []),
        "start_s": args.start, "session_complete": session.complete,
        "session_damage": str(seen.damage) if seen.damage else session.damage,
        "recorded_param_changes": len(seen.param_changes_s),
        "followed_param_changes": params == session.params and args.start <= 0,
    })
    return extra


def _progress_bar(total_known: bool) -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        if not total_known:  # an unfinished file has no statistics: count without a bar
            print(f"\r{done} frames", end="", file=sys.stderr)
            return
        width = 40
        filled = width * min(done, total) // max(total, 1)
        print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} frames", end="", file=sys.stderr)

    return show
