"""Sweep scaling: the same 16 short simulator runs on 1 and on 2 local worker processes.

`sweep_speedup_2_workers` is the wall time with 1 worker over the time with 2,
pool start-up included (each pool starts fresh, and each sweep writes to a new
folder, so nothing is read back from the other). The runs are independent
processes, so on two idle cores it approaches 2; a loaded machine shows less.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from app.sweep import runner, spec, tasks

SPEC = """
[sweep]
backends = ["ekf"]
[[inputs]]
kind = "sim"
world = "lab"
drive = "loop"
seconds = {seconds}
seeds = [1, 2, 3, 4]
[grid]
spikes.slope_diff_rad = [0.6, 1.0]
association.cap_m = [0.2, 0.3]
"""
SECONDS = 4  # simulated seconds per run: about 1 s of work each, ~25 s for the whole part


def _sweep_s(todo: list[tasks.Task], out: Path, workers: int) -> float:
    start = time.perf_counter()
    outcome = runner.run_sweep(todo, out, workers=workers)
    elapsed = time.perf_counter() - start
    if outcome.failed or outcome.ran != len(todo):
        raise RuntimeError(f"sweep bench: {outcome.failed} of {len(todo)} runs failed")
    return elapsed


def run(seconds: float = SECONDS) -> dict[str, float]:
    with tempfile.TemporaryDirectory(prefix="slamdesk-bench-sweep-") as tmp:
        folder = Path(tmp)
        path = folder / "spec.toml"
        path.write_text(SPEC.format(seconds=seconds), encoding="utf-8")
        todo = tasks.plan(spec.load_spec(path))
        one = _sweep_s(todo, folder / "one", 1)
        two = _sweep_s(todo, folder / "two", 2)
    return {"sweep_16_runs_1_worker_s": round(one, 2), "sweep_16_runs_2_workers_s": round(two, 2),
            "sweep_speedup_2_workers": round(one / two, 2)}
