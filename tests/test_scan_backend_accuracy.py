"""hector and rbpf on the 57-degree Kinect pseudo-scan alone (no landmarks): the targets of issue 10.

Marked `accuracy` (skipped by the default suite). Each run goes through the command line on the
real Open Interface path, as tests/test_accuracy.py does; runs are shared between the tests.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from app.cli import main

pytestmark = pytest.mark.accuracy
_RUNS: dict[tuple[str, str], dict[str, Any]] = {}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Any:
    base = tmp_path_factory.mktemp("scan_backends")

    def run(world: str, backend: str) -> dict[str, Any]:
        if (world, backend) not in _RUNS:
            out = base / f"{world}_{backend}"
            code = main(["sim", "--world", world, "--drive", "loop", "--seed", "1", "--backend", backend,
                         "--quiet", "--out", str(out)])
            assert code == 0
            _RUNS[world, backend] = json.loads((out / "metrics.json").read_text())
        return _RUNS[world, backend]

    return run


@pytest.mark.timeout(900)
@pytest.mark.parametrize("backend", ["hector", "rbpf"])
def test_lab_loop_within_15_cm(runs: Any, backend: str) -> None:
    ate = runs("lab", backend)["ate_rmse_m"]
    assert ate["slam"] <= 0.15, ate


@pytest.mark.timeout(900)
@pytest.mark.parametrize("backend", ["hector", "rbpf"])
def test_corridor_loop_within_30_cm(runs: Any, backend: str) -> None:
    ate = runs("corridor", backend)["ate_rmse_m"]
    assert ate["slam"] <= 0.30, ate


@pytest.mark.timeout(900)
@pytest.mark.parametrize("world", ["lab", "corridor", "featureless-room"])
def test_rbpf_beats_odometry_in_every_world(runs: Any, world: str) -> None:
    ate = runs(world, "rbpf")["ate_rmse_m"]
    assert ate["slam"] < ate["odom"], ate
