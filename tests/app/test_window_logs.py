"""File > Open log: a recorded laser log replayed in a real window (the CC-BY Radish intel excerpt)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.sweep.spec import parse_spec
from app.window.connect_dialog import ConnectChoice
from app.window.log_source import EndOfLogError, LogData, LogSource, load_log, read_replay
from app.window.main_window import MainWindow
from app.window.sweep_dialog import open_sweep_dialog
from drivers.logs.carmen import CarmenReader

EXCERPT = Path(__file__).resolve().parents[1] / "data" / "intel_excerpt.clf"


def _scan_stamps() -> list[float]:
    reader = CarmenReader(EXCERPT)
    try:
        return [r.stamp_s for r in reader.messages() if type(r).__name__ == "Scan"]
    finally:
        reader.close()


def _open(qtbot, window: MainWindow, path: Path) -> None:  # type: ignore[no-untyped-def]
    with qtbot.waitSignal(window.log_replay.loaded, timeout=20_000):
        window.open_session(path)  # not an .mcap: it opens as a log


def test_a_log_replays_to_its_end_with_one_pose_per_scan(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    window = make_window()  # on the simulated lab, EKF: the log switches to a scan backend
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)  # as fast as possible
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000):
        _open(qtbot, window, EXCERPT)
    stamps, slam, odom = window.model.stamped_poses()
    assert stamps == _scan_stamps() and len(stamps) == 131  # every scan, stamped with the log's ipc_timestamp
    assert len(slam) == len(odom) == 131
    window.redraw()
    latest = window.model.latest
    assert latest is not None and latest.result.backend is not None and latest.result.backend.backend == "hector"
    assert latest.result.grid is not None
    logodds = np.asarray(latest.result.grid.logodds)
    assert np.count_nonzero(logodds > 0) > 50 and np.count_nonzero(logodds < 0) > 1000  # walls and free space
    assert window.params.params.frontend.backend == "hector" and window.params.params.grid.beam_step == 1
    assert window.replay_path == EXCERPT and window.replay_bar.isVisible()
    assert not window.teleop_panel.isEnabled() and not window.record_button.isEnabled()
    assert window.replay_bar.play.text().endswith("Play")  # ended
    assert window.replay_bar.time.text().endswith("0:25")  # the log's 25 s
    assert not window.depth_view.placeholder.isHidden() and window.depth_view.plot.isHidden()
    assert "No depth in this log" in window.depth_view.placeholder.text()
    assert window.status.source.text().startswith("Source: log intel_excerpt.clf (carmen, 131 scans")
    x, _ = window.slice_plot.points.getData()
    assert x is not None and np.count_nonzero(np.isfinite(x)) > 100  # the laser scan is the slice
    with qtbot.waitSignal(window.exported, timeout=20_000):
        assert window.export_to(tmp_path / "window")
    assert main(["log", str(EXCERPT), "--backend", "hector", "--quiet", "--out", str(tmp_path / "cli")]) == 0
    for name in ("trajectory_est.tum", "trajectory_odom.tum"):  # the window and the command line agree
        assert (tmp_path / "window" / name).read_text() == (tmp_path / "cli" / name).read_text()


def test_seek_and_a_backend_switch_rerun_the_log(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    _open(qtbot, window, EXCERPT)
    qtbot.waitUntil(lambda: window.model.latest is not None, timeout=10_000)
    window.replay_bar.play.setChecked(False)  # pause, then seek 10 s in: SLAM restarts there
    t0 = _scan_stamps()[0]
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000,
                          check_params_cb=lambda u: u.result.frame_index == 0 and u.result.stamp_s >= t0 + 10.0):
        window.session.send_seek(10.0)
    assert 10.0 <= window.model.latest.sim_time_s < 10.5  # type: ignore[union-attr]
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000):
        window.backend_features.choice.choose("ekf")  # re-runs the log from its start, now with the EKF
    stamps, _, _ = window.model.stamped_poses()
    assert stamps == _scan_stamps()
    latest = window.model.latest
    assert latest is not None and latest.result.backend is None and latest.params.frontend.backend == "ekf"
    assert window.replay_path == EXCERPT
    assert "spikes from the laser scan" in window.status.warning.toolTip()  # the EKF on a log says what it maps
    dialog = open_sweep_dialog(window)  # Tools > Sweep on the log runs `slamdesk log`
    spec = parse_spec(dialog.spec_tree(), EXCERPT.parent)
    assert dialog.source.kind == "log" and spec.inputs[0].kind == "log" and spec.inputs[0].path == str(EXCERPT)
    dialog.close()
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):  # back to the lab: depth and slice return
        window.connect_source(ConnectChoice("sim", "lab", 1))
    window.redraw()
    assert not window.log_replay.active and window.replay_path is None
    assert window.depth_view.placeholder.isHidden() and not window.depth_view.plot.isHidden()
    assert window.slice_plot._legend.getLabel(window.slice_plot.points).text == "slice"


def test_a_malformed_log_is_a_message_and_the_window_keeps_its_source(  # type: ignore[no-untyped-def]
        qtbot, make_window, tmp_path: Path) -> None:
    window = make_window()
    lines = EXCERPT.read_text(encoding="latin-1").splitlines()
    bad_line = next(i for i, line in enumerate(lines) if line.startswith("FLASER") and i > 20)
    lines[bad_line] = lines[bad_line].replace("FLASER 180 ", "FLASER 180 x", 1)
    bad = tmp_path / "broken.clf"
    bad.write_text("\n".join(lines) + "\n", encoding="latin-1")
    before = window.model.version
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=20_000) as failed:
        window.open_session(bad)
    assert f"broken.clf:{bad_line + 1}" in failed.args[0]
    box = window.log_replay.error_box
    assert box is not None and box.isVisible() and f"broken.clf:{bad_line + 1}" in box.text()
    assert box.windowTitle() == "Cannot open log"
    box.accept()
    assert window.replay_path is None and window.session.active
    assert window.model.source is not None and window.model.source.name.startswith("simulated")
    qtbot.waitUntil(lambda: window.model.version > before + 5, timeout=10_000)  # the lab still runs
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=20_000) as failed:
        window.log_replay.open_log(tmp_path / "missing.clf")
    assert "no such log file" in failed.args[0]
    (tmp_path / "notes.txt").write_text("hello there\n")
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=20_000) as failed:
        window.log_replay.open_log(tmp_path / "notes.txt")
    assert "unknown log format" in failed.args[0]
    window.log_replay.error_box.accept()  # type: ignore[union-attr]
    assert window.model.source.name.startswith("simulated")


def test_replay_keeps_to_the_log_clock(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    """At 4x, 30 scans spanning several log seconds cannot finish in less than a quarter of that."""
    window = make_window(connect=False)
    data = load_log(EXCERPT)
    short = LogData(data.path, data.format, data.steps[:30], data.times_s[:30])
    window.replay_bar.speed.setCurrentIndex(4)  # 4x
    assert window.replay_bar.speed.currentData() == 4.0
    started = time.perf_counter()
    with qtbot.waitSignal(window.session.run_complete, timeout=30_000):
        window.open_replay(lambda: LogSource(short), data.path)
    elapsed = time.perf_counter() - started
    assert short.duration_s > 3.0
    assert elapsed >= 0.9 * short.duration_s / 4.0
    assert len(window.model.stamped_poses()[0]) == 30


def test_log_source_steps_seeks_and_ends() -> None:
    data = load_log(EXCERPT)
    assert isinstance(read_replay(EXCERPT), LogData)
    source = LogSource(data)
    assert source.duration_s == pytest.approx(data.times_s[-1]) and data.times_s[0] == 0.0
    first = source.tick()
    assert first.laser is not None and first.laser.stamp_s == _scan_stamps()[0] and first.frame.depth_mm.size == 0
    assert source.next_gap_s == pytest.approx(data.times_s[1])
    source.seek(20.0)
    tick = source.tick()
    assert tick.laser is not None and tick.laser.stamp_s - _scan_stamps()[0] >= 20.0
    assert source.position_s >= 20.0
    source.seek(data.duration_s + 1.0)
    with pytest.raises(EndOfLogError):
        source.tick()


def test_a_session_by_another_name_is_replayed_as_a_session(tmp_path: Path) -> None:
    fake = tmp_path / "session.bin"
    fake.write_bytes(b"\x89MCAP0\r\n" + b"\0" * 16)
    assert read_replay(fake) == fake
