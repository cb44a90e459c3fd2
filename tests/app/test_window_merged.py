"""The window's simulated lab carries the default laser: the merged scan live, in the slice plot and in recordings."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.window.connect_dialog import ConnectChoice
from core.params import SlamParams
from core.scan_merge import SOURCE_KINECT, SOURCE_LASER

MERGED = SlamParams().with_value("frontend.backend", "hector").with_value("frontend.scan", "merged")


def _sources(window) -> set[int]:  # type: ignore[no-untyped-def]
    latest = window.model.latest
    if latest is None or latest.result.scan_source is None:
        return set()
    return set(np.asarray(latest.result.scan_source).tolist())


def test_the_simulated_lab_merges_its_laser_into_the_slice_plot(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    window.params.apply(MERGED)
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    qtbot.waitUntil(lambda: {SOURCE_KINECT, SOURCE_LASER} <= _sources(window), timeout=10_000)
    window.redraw()
    x, _ = window.slice_plot.merged_laser.getData()
    kx, _ = window.slice_plot.merged_kinect.getData()
    assert x is not None and np.isfinite(x).sum() > 100 and kx is not None and np.isfinite(kx).sum() > 10


def test_a_window_recording_keeps_the_laser_scans_for_a_merged_replay(qtbot, make_window,  # type: ignore[no-untyped-def]
                                                                       tmp_path: Path) -> None:
    window = make_window()
    path = tmp_path / "merged.mcap"
    window.start_recording(path)
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.sim_time_s > 1.5, timeout=20_000)
    with qtbot.waitSignal(window.session.recording, timeout=10_000, check_params_cb=lambda s: not s.active):
        window.stop_recording()
    assert _sources(window) == set()  # recorded with the Kinect scan: the laser was not used, only kept
    window.params.apply(MERGED)
    window.open_session(path)
    qtbot.waitUntil(lambda: window.replay_path == path and SOURCE_LASER in _sources(window), timeout=20_000)
