"""The graph backend in the simulated lab on the loop drive: the target of issue 11.

Marked `accuracy` (skipped by the default suite). Each run goes through the command line,
as tests/test_accuracy.py does, on the 57-degree Kinect pseudo-scan with no landmarks.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main

pytestmark = pytest.mark.accuracy


def run_sim(out: Path, backend: str, seed: int) -> dict:
    code = main(["sim", "--world", "lab", "--drive", "loop", "--seed", str(seed), "--backend", backend,
                 "--quiet", "--out", str(out)])
    assert code == 0
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.timeout(900)
def test_graph_beats_hector_in_the_lab_loop(tmp_path: Path) -> None:
    graph = run_sim(tmp_path / "graph", "graph", 1)
    hector = run_sim(tmp_path / "hector", "hector", 1)
    assert graph["ate_rmse_m"]["slam"] <= 0.08
    assert graph["ate_rmse_m"]["slam"] < hector["ate_rmse_m"]["slam"]
