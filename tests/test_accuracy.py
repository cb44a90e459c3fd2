"""Long simulator runs against ground truth: the targets of issue 2.

Marked `accuracy`: the default suite skips them and `.ci/run` runs them as a
separate step (`python -m pytest -m accuracy`). Each run goes through the
full command-line path, including the serial Open Interface link.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from app.cli import main

pytestmark = pytest.mark.accuracy


def run_sim(out: Path, drive: str, seed: int) -> dict:
    code = main(["sim", "--world", "lab", "--drive", drive, "--seed", str(seed), "--quiet", "--out", str(out)])
    assert code == 0
    return json.loads((out / "metrics.json").read_text())


def _loop_nees(args: tuple[str, int]) -> float:
    out, seed = args
    return float(run_sim(Path(out) / f"seed{seed}", "loop", seed)["nees_mean"])


def test_rotate_heading_error(tmp_path: Path) -> None:
    m = run_sim(tmp_path, "rotate", 1)
    assert m["heading_err_pct"]["odom"] >= 15.0
    assert m["heading_err_pct"]["slam"] <= 2.0


@pytest.mark.timeout(900)
def test_loop_ate(tmp_path: Path) -> None:
    m = run_sim(tmp_path, "loop", 1)
    assert m["ate_rmse_m"]["slam"] <= 0.3 * m["ate_rmse_m"]["odom"]
    assert m["ate_rmse_m"]["slam"] <= 0.15


@pytest.mark.timeout(3000)  # twenty 140 s loops on two cores: about 8 minutes here
def test_loop_nees_over_twenty_seeds(tmp_path: Path) -> None:
    with ProcessPoolExecutor(max_workers=2) as pool:
        nees = list(pool.map(_loop_nees, [(str(tmp_path), seed) for seed in range(1, 21)]))
    (tmp_path / "nees.json").write_text(json.dumps(nees))
    assert float(np.mean(nees)) <= 6.0, nees
