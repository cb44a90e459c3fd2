"""A landmark log in the window: its own legend and the landmark RMSE of `slamdesk log` (small synthetic
MRCLAM folders)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.window.connect_dialog import ConnectChoice
from app.window.log_options import LogOptions
from app.window.main_window import MainWindow
from app.window.map_legend import SIGHTINGS_NAME, SURVEYED_NAME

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
