"""Sweeps on the local process pool and on a real Dask LocalCluster: the same results, failures recorded,
a killed sweep resumed with only its unfinished runs."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.cli import main
from app.sweep import outputs, runner, spec, tasks

GRID = ('[sweep]\nbackends = ["ekf"]\n[[inputs]]\nkind = "sim"\nseconds = 2\nseeds = [{seeds}]\n'
        '[grid]\nspikes.slope_diff_rad = [0.3, 1.0]\nassociation.l = [0.01, 0.2]\n')


@pytest.fixture(scope="module")
def cluster() -> Iterator[object]:
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as made:
        yield made


def write_spec(folder: Path, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def reproducible(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if not outputs.is_timing(k)} for row in rows]


def test_pool_and_cluster_give_identical_results(tmp_path: Path, cluster: object) -> None:
    sweep = spec.load_spec(write_spec(tmp_path, GRID.format(seeds="1")))
    todo = tasks.plan(sweep)
    local = runner.run_sweep(todo, tmp_path / "local", workers=2)
    remote = runner.run_sweep(todo, tmp_path / "cluster", scheduler=cluster.scheduler_address)  # type: ignore[attr-defined]
    assert local.ran == remote.ran == 4 and local.failed == remote.failed == 0
    for out, outcome in ((tmp_path / "local", local), (tmp_path / "cluster", remote)):
        outputs.write_all(out, todo, outcome.results, "ate_rmse_m.slam")
    a, b = read_csv(tmp_path / "local" / "results.csv"), read_csv(tmp_path / "cluster" / "results.csv")
    assert len(a) == 4 and all(math.isfinite(float(r["ate_rmse_m.slam"])) for r in a)
    assert {r["spikes.slope_diff_rad"] for r in a} == {"0.3", "1.0"}
    assert "nees_mean" in a[0] and "median_ms.pipeline_ms" in a[0]
    assert reproducible(a) == reproducible(b)
    # the parameters reached the runs: the spike threshold changes what the EKF sees
    assert len({r["nees_mean"] for r in a}) > 1


@pytest.mark.parametrize("where", ["local", "cluster"])
def test_a_failing_run_is_recorded_and_the_rest_finish(tmp_path: Path, cluster: object, where: str) -> None:
    (tmp_path / "broken.mcap").write_bytes(b"this is not a recording")
    text = ('[sweep]\n[[inputs]]\nkind = "session"\npath = "broken.mcap"\n'
            '[[inputs]]\nkind = "sim"\nseconds = 1\n[grid]\nspikes.slope_diff_rad = [0.6, 1.2]\n')
    todo = tasks.plan(spec.load_spec(write_spec(tmp_path, text)))
    scheduler = cluster.scheduler_address if where == "cluster" else None  # type: ignore[attr-defined]
    outcome = runner.run_sweep(todo, tmp_path / "out", workers=2, scheduler=scheduler)
    statuses = [outcome.results[t.key].status for t in todo]
    assert statuses == ["failed", "failed", "ok", "ok"]
    assert "not an MCAP file" in outcome.results[todo[0].key].error
    assert (tmp_path / "out" / "runs" / todo[0].key / "error.txt").is_file()
    assert not (tmp_path / "out" / "runs" / todo[0].key / "metrics.json").exists()
    outputs.write_all(tmp_path / "out", todo, outcome.results, "ate_rmse_m.slam")
    rows = read_csv(tmp_path / "out" / "results.csv")
    assert [r["status"] for r in rows] == statuses
    assert "not an MCAP file" in rows[0]["error"] and rows[2]["error"] == ""


def finished(out: Path) -> dict[str, int]:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/metrics.json")}


def test_a_killed_sweep_reruns_only_its_unfinished_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_spec(tmp_path, GRID.format(seeds="1, 2"))  # 8 runs
    out = tmp_path / "out"
    command = [sys.executable, "-m", "app.cli", "sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not finished(out) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)  # polling for the first result, bounded by the deadline
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes
        proc.wait(timeout=30)
    before = finished(out)
    assert 0 < len(before) < 8
    assert not (out / "results.csv").exists()
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["runs"] == 8 and summary["skipped"] == len(before) and summary["ran"] == 8 - len(before)
    after = finished(out)
    assert len(after) == 8
    assert all(after[key] == mtime for key, mtime in before.items())  # finished runs were not redone
    rows = read_csv(out / "results.csv")
    assert [r["status"] for r in rows] == ["ok"] * 8
    assert (out / "heatmap.png").read_bytes().startswith(b"\x89PNG")
