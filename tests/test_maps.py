"""Maps from the simulator: the low boxes reach the grid (default suite); the bare room's size and
the corridor's lines (accuracy runs, marked)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from core.grid import GridMap, inner_extent_m
from core.records import Pose2D
from drivers.sim.world import load_world


def read_map(out: Path) -> GridMap:
    """The grid back from map.pgm + map.yaml (what an operator would open)."""
    _magic, _comment, size, _maxval, pixels = (out / "map.pgm").read_bytes().split(b"\n", 4)
    width, height = (int(v) for v in size.split())
    image = np.frombuffer(pixels, dtype=np.uint8).reshape(height, width)
    yaml = dict(line.split(": ", 1) for line in (out / "map.yaml").read_text().splitlines())
    origin = [float(v) for v in yaml["origin"].strip("[]").split(",")]
    prob = 1.0 - np.flipud(image).astype(float) / 255.0
    logodds = np.log((prob + 1e-9) / (1.0 - prob + 1e-9))
    logodds[np.flipud(image) == 205] = 0.0
    return GridMap(logodds.astype(np.float32), float(yaml["resolution"]), origin[0], origin[1])


def occupied_near(grid: GridMap, x_m: float, y_m: float, radius_m: float) -> bool:
    rows, cols = grid.shape
    r, c = grid.cell_of(np.array([x_m]), np.array([y_m]))
    k = int(radius_m / grid.resolution_m)
    window = grid.probability()[max(0, r[0] - k): r[0] + k + 1, max(0, c[0] - k): c[0] + k + 1]
    return bool(np.any(window > 0.65))


def run(out: Path, *argv: str) -> dict:
    assert main(["sim", "--quiet", "--out", str(out), *argv]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_both_low_boxes_are_occupied_with_the_default_band(tmp_path: Path) -> None:
    run(tmp_path, "--world", "lab", "--drive", "loop", "--seconds", "30", "--seed", "1")
    grid = read_map(tmp_path)
    world = load_world("lab")
    for x, y in ((2.3, 3.0), (5.2, 0.5)):  # the 0.19 m and the 0.39 m box, world frame
        p = Pose2D(x, y, 0.0).relative_to(world.start)
        assert occupied_near(grid, p.x_m, p.y_m, 0.3), (x, y)
    # and a spot in the middle of the lab's free floor is not
    free = Pose2D(2.2, 1.4, 0.0).relative_to(world.start)
    assert not occupied_near(grid, free.x_m, free.y_m, 0.1)


@pytest.mark.accuracy
@pytest.mark.timeout(900)
def test_featureless_room_size_from_the_map(tmp_path: Path) -> None:
    run(tmp_path, "--world", "featureless-room", "--drive", "figure8", "--seconds", "120", "--seed", "1")
    width, height = inner_extent_m(read_map(tmp_path), 0.0, 0.0)  # the start is the room's centre
    assert abs(width - 4.50) <= 0.10 and abs(height - 3.18) <= 0.10, (width, height)


@pytest.mark.accuracy
@pytest.mark.timeout(1200)
def test_lines_help_in_the_corridor(tmp_path: Path) -> None:
    both = run(tmp_path / "ekf", "--world", "corridor", "--drive", "loop", "--seed", "1", "--backend", "ekf")
    spikes = run(tmp_path / "spikes", "--world", "corridor", "--drive", "loop", "--seed", "1",
                 "--backend", "ekf-spikes")
    (tmp_path / "corridor.json").write_text(json.dumps({"ekf": both["ate_rmse_m"], "ekf-spikes": spikes["ate_rmse_m"]}))
    assert both["ate_rmse_m"]["slam"] < spikes["ate_rmse_m"]["slam"]
