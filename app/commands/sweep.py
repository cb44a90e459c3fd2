"""`slamdesk sweep SPEC.toml --out DIR`: many headless runs over a parameter grid, locally or on a Dask cluster.

DIR receives runs/<key>/ (metrics.json, thumb.png, task.json) per run,
results.csv, heatmap.png and contact_sheet.png. Finished runs are kept: the
same command again runs only what is missing, so a stopped sweep resumes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.sweep.runner import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", type=Path, help="sweep spec (TOML; see resources/sweeps/example.toml)")
    parser.add_argument("--out", type=Path, required=True, help="output directory (reused to resume)")
    parser.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                        help="run on a Dask cluster through this scheduler instead of locally")
    parser.add_argument("--metric", default=None, help="metric of the heatmap and of 'best' (default: the spec's)")
    parser.add_argument("--goal", choices=("min", "max"), default=None, help="best is the lowest or the highest")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from app.sweep import outputs, runner, spec, tasks

    if args.scheduler is not None and "://" not in args.scheduler:
        raise ValueError(f"--scheduler: expected an address such as tcp://host:8786, got {args.scheduler!r}")
    sweep = spec.load_spec(args.spec)
    metric, goal = args.metric or sweep.metric, args.goal or sweep.goal
    todo = tasks.plan(sweep)
    show = not args.quiet and sys.stderr.isatty()
    outcome = runner.SweepOutcome()
    try:
        outcome = runner.run_sweep(todo, args.out, args.workers, args.scheduler, progress_bar if show else None)
    finally:  # also on Ctrl+C: what finished is written out
        if show:
            print(file=sys.stderr)
        results = outcome.results or _finished(todo, args.out)
        outputs.write_all(args.out, todo, results, metric, goal)
    best = outputs.best_setting(todo, outcome.results, metric, goal)
    print(json.dumps({"runs": len(todo), "ran": outcome.ran, "skipped": outcome.skipped, "failed": outcome.failed,
                      "best": dict(best[0]) if best else None, metric: best[1] if best else None,
                      "results": str(args.out / "results.csv")}))
    if outcome.failed:
        print(f"slamdesk: warning: {outcome.failed} of {len(todo)} runs failed (their error is in results.csv "
              f"and runs/<key>/error.txt)", file=sys.stderr)
    return 0 if outcome.failed < len(todo) else 1


def _finished(todo: list, out: Path) -> dict:  # type: ignore[type-arg]
    from app.sweep.tasks import load_result

    found = {t.key: load_result(t, out) for t in todo}
    return {k: r for k, r in found.items() if r is not None}


def progress_bar(p: Progress) -> None:
    """The bar of `slamdesk replay`, counting runs: done, failed, left and the time to go."""
    width = 40
    finished = p.done + p.failed
    filled = width * finished // max(p.total, 1)
    eta = "--:--" if p.eta_s is None else f"{int(p.eta_s // 60)}:{int(p.eta_s % 60):02d}"
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {finished}/{p.total} runs, {p.failed} failed, "
          f"{p.remaining} left, ETA {eta} ", end="", file=sys.stderr)
