"""A landmark log in the window: its own legend, the landmark RMSE of `slamdesk log`, a percentage while it is
read, and Tools > Sweep with the options the log was opened with (small synthetic MRCLAM folders)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QPushButton

from app.cli import main
from app.sweep import spec as sweep_spec
from app.sweep.tasks import command_argv, plan, run_task
from app.window.connect_dialog import ConnectChoice
from app.window.log_options import LogOptions
from app.window.log_replay import CANCELLED
from app.window.main_window import MainWindow
from app.window.map_legend import SIGHTINGS_NAME, SURVEYED_NAME
from app.window.sweep_dialog import open_sweep_dialog

sys.path.insert(0, str(Path(__file__).parent))
from mrclam_circuit import write_circuit  # noqa: E402

EXCERPT = Path(__file__).resolve().parents[1] / "data" / "intel_excerpt.clf"


def _open(qtbot, window: MainWindow, path: Path, options: LogOptions) -> None:  # type: ignore[no-untyped-def]
    with qtbot.waitSignal(window.log_replay.loaded, timeout=20_000):
        window.log_replay.open_log(path, options)


def _replay_to_the_end(qtbot, window: MainWindow, path: Path, options: LogOptions) -> None:  # type: ignore[no-untyped-def]
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)  # as fast as possible
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000):
        _open(qtbot, window, path, options)
    window.redraw()


def _legend(window: MainWindow) -> list[str]:
    return [label.text for _, label in window.map.legend.items]


def _points(item) -> int:  # type: ignore[no-untyped-def]
    x, _ = item.getData()
    return 0 if x is None else int(np.isfinite(np.asarray(x, dtype=float)).sum())


def test_a_landmark_log_lists_only_what_it_draws_and_the_lab_gets_its_legend_back(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path) -> None:
    window = make_window()  # the simulated lab
    qtbot.waitUntil(lambda: window.redraws > 0, timeout=10_000)
    lab = _legend(window)
    assert {"walls (truth)", "ground truth", "line landmarks", "observations"} <= set(lab)
    folder = write_circuit(tmp_path / "circuit", robots=(1,))
    _replay_to_the_end(qtbot, window, folder, LogOptions(association="ids"))
    assert _legend(window) == ["landmarks", "2σ ellipses", "re-detections", SIGHTINGS_NAME, "SLAM",
                               "dead reckoning", "robot", SURVEYED_NAME]
    for sample, label in window.map.legend.items:  # every entry is drawn ...
        assert _points(sample.item) > 0, label.text
    for layer in (window.map.walls, window.map.truth, window.map.line_segments, window.map.line_bands):
        assert _points(layer) == 0  # ... and what a landmark log does not draw is not listed
    landmark_log = _legend(window)
    _replay_to_the_end(qtbot, window, folder, LogOptions(association="ours"))
    assert _legend(window) == landmark_log  # the sighting EKF gates by Mahalanobis distance: no radius drawn
    assert all(o.radius_m == 0.0 for o in window.model.latest.result.observations)  # type: ignore[union-attr]
    with qtbot.waitSignal(window.redrawn, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    assert _legend(window) == lab


@pytest.mark.parametrize("association", ["ids", "ours"])
def test_the_landmark_rmse_is_slamdesk_logs_and_follows_the_replay(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path, association: str) -> None:
    folder = write_circuit(tmp_path / "circuit", robots=(1,))
    window = make_window(connect=False)
    scores: list[float] = []
    window.session.update_ready.connect(lambda u: scores.append(u.score.slam_m) if u.score is not None else None)
    _replay_to_the_end(qtbot, window, folder, LogOptions(association=association))
    assert main(["log", str(folder), "--robot", "1", "--association", association, "--quiet",
                 "--out", str(tmp_path / "cli")]) == 0
    metrics = json.loads((tmp_path / "cli" / "metrics.json").read_text())
    final = window.model.latest.score  # type: ignore[union-attr]
    assert final is not None
    assert (final.slam_m, final.odom_m) == (metrics["landmark_rmse_m"]["slam"], metrics["landmark_rmse_m"]["odom"])
    assert final.scored == metrics["landmarks_scored"] == 5 and final.slam_m > 0.0
    assert window.status.score.isVisible()
    assert window.status.score.text() == f"landmark RMSE {final.slam_m:.3f} m (dead reckoning {final.odom_m:.3f} m)"
    assert window.status.score.width() >= window.status.score.sizeHint().width()  # the figure is never cut
    source = window.status.source  # the long source name gives way instead of widening the window
    assert source.minimumSizeHint().width() < source.sizeHint().width() and "association" in source.text()
    assert len(set(scores)) >= 5 and scores[-1] == final.slam_m  # scored as the map grew, not only at the end


def test_a_log_without_a_survey_shows_no_rmse_and_the_lab_none_at_all(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path) -> None:
    folder = write_circuit(tmp_path / "unsurveyed", robots=(1,), surveyed=False)
    window = make_window()
    _replay_to_the_end(qtbot, window, folder, LogOptions(association="ids"))
    assert window.model.latest.score is None  # type: ignore[union-attr]
    assert window.status.score.isVisible() and window.status.score.text() == "landmark RMSE n/a"
    assert "no surveyed landmarks" in window.status.score.toolTip()
    assert not window.status.people.isVisible()  # no depth image, no people to blank: the score takes its place
    assert SURVEYED_NAME not in _legend(window) and "landmarks" in _legend(window)
    with qtbot.waitSignal(window.redrawn, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    assert not window.status.score.isVisible() and window.status.people.isVisible()


def test_reading_shows_a_rising_percentage_and_cancel_still_stops_it(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path) -> None:
    folder = write_circuit(tmp_path / "long", robots=(1,), seconds=1500.0)  # 75,000 odometry rows
    window = make_window()
    replay = window.log_replay
    seen: list[tuple[int, int, int]] = []  # (percent, the box's value, its maximum)
    replay.percent.connect(lambda p: seen.append((p, replay.progress_box.value(), replay.progress_box.maximum())))
    _open(qtbot, window, folder, LogOptions())
    percents = [p for p, _, _ in seen]
    assert percents == sorted(percents) and len(set(percents)) >= 8 and percents[-1] >= 90 and max(percents) <= 99
    assert all(value == p and maximum == 100 for p, value, maximum in seen)  # the box shows it, out of 100
    assert replay.progress_box is None and window.replay_path == folder  # the box closed, the replay runs

    window.connect_source(ConnectChoice("sim", "lab", 1))
    started: list[object] = []
    replay.loaded.connect(started.append)
    clicked: list[int] = []

    def cancel_midway(percent: int) -> None:
        box = replay.progress_box
        if percent >= 20 and box is not None and not clicked:
            clicked.append(percent)
            next(b for b in box.findChildren(QPushButton) if b.text() == "Cancel").click()

    replay.percent.connect(cancel_midway)
    with qtbot.waitSignal(replay.load_failed, timeout=20_000) as failed:
        replay.open_log(folder, LogOptions())
    assert failed.args[0] == CANCELLED and clicked and replay.progress_box is None
    before = window.model.version
    qtbot.waitUntil(lambda: window.model.version > before + 5, timeout=10_000)  # the lab runs on
    assert not started and window.replay_path is None


def test_a_sweep_on_a_mrclam_robot_runs_slamdesk_log_with_the_logs_options(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path) -> None:
    folder = write_circuit(tmp_path / "circuit", robots=(1, 2))  # two robots: `slamdesk log` needs --robot
    window = make_window(connect=False)
    _open(qtbot, window, folder, LogOptions(robot=2, association="ids", lenient=True))
    dialog = open_sweep_dialog(window)
    assert dialog.source.describe() == "log circuit (robot 2, association ids, lenient on)"
    assert [dialog.backend_box.itemText(i) for i in range(dialog.backend_box.count())] == ["ekf"]
    assert dialog.metric_box.currentText() == "landmark_rmse_m.slam" and dialog.run_button.isEnabled()
    spec = sweep_spec.parse_spec(dialog.spec_tree(), folder / "dialog.toml")
    task = plan(spec)[0]
    argv = command_argv(task, tmp_path / "out")
    assert argv[argv.index("--robot") + 1] == "2" and "--lenient" in argv
    assert argv[argv.index("--association") + 1] == "ids"
    result = run_task(task)
    assert result.status == "ok", result.error
    assert result.metrics["robot"] == 2 and np.isfinite(result.metrics["landmark_rmse_m"]["slam"])
    dialog.close()

    _open(qtbot, window, folder, LogOptions(robot=1, association="ours"))
    dialog = open_sweep_dialog(window)  # the association goes with the log
    assert dialog.source.describe() == "log circuit (robot 1, association ours)"
    task = plan(sweep_spec.parse_spec(dialog.spec_tree(), folder / "dialog.toml"))[0]
    argv = command_argv(task, tmp_path / "out")
    assert dialog.run_button.isEnabled() and argv[argv.index("--association") + 1] == "ours"
    dialog.close()


def test_a_sweep_on_a_cropped_laser_log_keeps_the_crop(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    _open(qtbot, window, EXCERPT, LogOptions(fov_deg=57.0, range_m=(0.6, 6.0)))
    dialog = open_sweep_dialog(window)
    spec = sweep_spec.parse_spec(dialog.spec_tree(), EXCERPT)
    argv = command_argv(plan(spec)[0], tmp_path / "out")
    assert argv[argv.index("--fov-deg") + 1] == "57.0" and argv[argv.index("--range-m") + 1] == "0.6:6"
    assert "--robot" not in argv and "--lenient" not in argv and dialog.backend_box.count() > 1
    dialog.close()
