"""A landmark log in the window: its own legend (small synthetic MRCLAM folders)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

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
