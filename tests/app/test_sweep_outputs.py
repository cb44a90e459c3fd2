"""results.csv, the best setting, the heatmap, the contact sheet and the thumbnails, on made-up results."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from app.sweep import outputs, pictures, raster, thumbs
from app.sweep.spec import SimInput
from app.sweep.tasks import Task, TaskResult


def grid_tasks() -> list[Task]:
    return [Task(f"k{a}{b}", SimInput("lab", "loop", 2.0, 1), "ekf", (("spikes.slope_diff_rad", a),
                                                                        ("association.l", b)), ())
            for a in (0.5, 1.0) for b in (0.01, 0.1, 0.2)]


def results_for(tasks: list[Task]) -> dict[str, TaskResult]:
    out = {}
    for i, task in enumerate(tasks):
        metrics = {"ate_rmse_m": {"slam": 0.1 * (i + 1), "odom": 1.0}, "backend": "ekf", "frames": 60}
        out[task.key] = TaskResult(task.key, "ok", metrics, wall_s=1.0)
    out[tasks[4].key] = TaskResult(tasks[4].key, "failed", error="ValueError: boom\ntraceback")
    out[tasks[5].key] = TaskResult(tasks[5].key, "ok", {"ate_rmse_m": {"slam": 0.05, "odom": 1.0}})
    return out


def test_results_csv_flattens_metrics_and_keeps_spec_order(tmp_path: Path) -> None:
    tasks = grid_tasks()
    results = results_for(tasks)
    del results[tasks[1].key]  # not run yet
    outputs.write_results_csv(tmp_path / "r.csv", tasks, results)
    with (tmp_path / "r.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [r["key"] for r in rows] == [t.key for t in tasks]
    assert rows[0]["ate_rmse_m.slam"] == "0.1" and rows[0]["spikes.slope_diff_rad"] == "0.5"
    assert rows[0]["metrics.backend"] == "ekf"  # clashes with the backend column
    assert rows[1]["status"] == "not run" and rows[1]["ate_rmse_m.slam"] == ""
    assert rows[4]["status"] == "failed" and rows[4]["error"] == "ValueError: boom"


def test_best_setting_is_the_best_mean_of_finite_values() -> None:
    tasks = grid_tasks()
    results = results_for(tasks)
    best = outputs.best_setting(tasks, results, "ate_rmse_m.slam", "min")
    assert best == (tasks[5].overrides, 0.05)
    worst = outputs.best_setting(tasks, results, "ate_rmse_m.slam", "max")
    assert worst is not None and worst[0] == tasks[3].overrides
    assert outputs.best_setting(tasks, results, "no.such.metric") is None
    assert math.isnan(outputs.metric_value(results[tasks[4].key], "ate_rmse_m.slam"))


def red_pixels(image: np.ndarray) -> np.ndarray:
    return (image[:, :, 0] == pictures.RED[0]) & (image[:, :, 1] == pictures.RED[1])


def test_heatmap_frames_the_best_cell_and_sheet_has_a_tile_per_cell() -> None:
    tasks = grid_tasks()
    results = results_for(tasks)
    image = pictures.heatmap(tasks, results, "ate_rmse_m.slam", ["spikes.slope_diff_rad", "association.l"])
    ys, xs = np.nonzero(red_pixels(image))
    assert ys.size > 0
    # best is row 1 (slope 1.0), column 2 (l 0.2): the frame is in the lower right of the grid
    assert ys.mean() > image.shape[0] / 2 and xs.mean() > image.shape[1] / 2
    sheet = pictures.contact_sheet(tasks, results, "ate_rmse_m.slam", ["spikes.slope_diff_rad", "association.l"])
    assert sheet.shape[0] >= 2 * 128 and sheet.shape[1] >= 3 * 128
    assert red_pixels(sheet).any()


def test_random_samples_are_binned() -> None:
    tasks = [Task(f"k{i}", SimInput("lab", "loop", 2.0, 1), "ekf", (("spikes.slope_diff_rad", 0.5 + i / 40),), ())
             for i in range(40)]
    bins = pictures.bins_for("spikes.slope_diff_rad", tasks)
    assert len(bins.labels) == pictures.BINS
    assert bins.index(0.5) == 0 and bins.index(0.5 + 39 / 40) == pictures.BINS - 1


def test_thumbnail_keeps_thin_walls_and_round_trips(tmp_path: Path) -> None:
    image = np.full((400, 400), thumbs.UNKNOWN, dtype=np.uint8)
    image[100:300, 100:300] = 255
    image[200, 100:300] = 0  # a one-cell wall
    stem = tmp_path / "map"
    stem.with_suffix(".pgm").write_bytes(b"P5\n# test\n400 400\n255\n" + image.tobytes())
    assert np.array_equal(thumbs.read_pgm(stem.with_suffix(".pgm")), image)
    png = thumbs.thumbnail_png(tmp_path, 64)
    small = raster.decode_grey_png(png)
    assert small is not None and small.shape == (64, 64)
    assert (small == 0).sum() >= 20  # the wall survived shrinking by ~3.3x
    assert (small == 255).any() and (small == thumbs.UNKNOWN).any()
