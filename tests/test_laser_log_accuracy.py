"""The scan backends on a simulated benchmark log, scored the way the benchmark logs are.

`slamdesk sim-log` writes the office tour (131 m, two laps of a ring corridor with two long blank
corridors) as a CARMEN log with a SICK-like 180-degree laser and the Create's wheel odometry,
with its true path and relations. Each backend runs through `slamdesk log`, full scan and
Kinect-like crop, and is scored with `slamdesk relations` (Kuemmerle et al. 2009) and the ATE
after a rigid 2D alignment to the true path. Marked `accuracy`: `.ci/run` runs it as its own step.

Measured (seed 1, at e2a9fe4, the final trajectories of core/final_trajectory.py), relation error
mean / ATE in m: hector 0.012 / 0.033, rbpf 0.009 / 0.045, graph 0.014 / 0.051 with the full scan;
with the crop hector 0.30 / 1.07, rbpf 0.029 / 0.173, graph 0.015 / 0.066. Dead reckoning: 3.99 / 12.4.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.cli import main
from core.landmark_slam import aligned_rmse_m
from drivers.logs.relations import read_tum

pytestmark = pytest.mark.accuracy
CROP = ["--fov-deg", "57", "--range-m", "0.6:6"]
# (relation error mean, aligned ATE) limits, m: about twice what seed 1 measures, so a regression shows.
LIMITS = {("hector", "full"): (0.02, 0.05), ("rbpf", "full"): (0.03, 0.10), ("graph", "full"): (0.04, 0.15),
          ("hector", "crop"): (0.45, 1.50), ("rbpf", "crop"): (0.08, 0.40), ("graph", "crop"): (0.05, 0.20)}
_RUNS: dict[tuple[str, str], dict[str, Any]] = {}


@pytest.fixture(scope="module")
def office(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("office")
    assert main(["sim-log", "--world", "office", "--drive", "tour", "--seed", "1", "--out", str(out)]) == 0
    return out


def aligned_ate_m(trajectory: Path, truth: Path) -> float:
    t_est, est = read_tum(trajectory)
    t_true, true = read_tum(truth)
    idx = np.clip(np.searchsorted(t_true, t_est), 0, len(t_true) - 1)
    assert np.all(np.abs(t_true[idx] - t_est) < 1e-3)  # one pose per scan, at the scan's own stamp
    return aligned_rmse_m(est[:, :2], true[idx, :2])


def scored(office: Path, backend: str, scan: str, capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    if (backend, scan) not in _RUNS:
        run = office / f"{backend}_{scan}"
        args = ["log", str(office / "office.clf"), "--backend", backend, "--quiet", "--out", str(run)]
        assert main(args + (CROP if scan == "crop" else [])) == 0
        capsys.readouterr()
        assert main(["relations", str(run / "trajectory_est.tum"), str(office / "office.relations")]) == 0
        result = json.loads(capsys.readouterr().out)
        result["ate_m"] = aligned_ate_m(run / "trajectory_est.tum", office / "truth.tum")
        _RUNS[backend, scan] = result
    return _RUNS[backend, scan]


@pytest.mark.timeout(1200)
@pytest.mark.parametrize(("backend", "scan"), list(LIMITS))
def test_backend_on_the_office_log(office: Path, backend: str, scan: str,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    result = scored(office, backend, scan, capsys)
    rel_limit, ate_limit = LIMITS[backend, scan]
    assert result["unscored"] == 0
    assert result["trans_mean_m"] <= rel_limit, result
    assert result["ate_m"] <= ate_limit, result


@pytest.mark.timeout(600)
def test_dead_reckoning_is_far_worse(office: Path, capsys: pytest.CaptureFixture[str]) -> None:
    hector = scored(office, "hector", "full", capsys)
    odom = office / "hector_full" / "trajectory_odom.tum"
    assert main(["relations", str(odom), str(office / "office.relations")]) == 0
    dead_reckoning = json.loads(capsys.readouterr().out)
    assert dead_reckoning["trans_mean_m"] > 20 * hector["trans_mean_m"]
    assert aligned_ate_m(odom, office / "truth.tum") > 1.0
