"""Recording from the window and replaying the file: controls, teleop lock-out, seek and re-run."""

from __future__ import annotations

from pathlib import Path

from app.window.main_window import MainWindow
from app.window.recording import RecordingStatus
from app.window.session_controls import recording_text
from drivers.session import open_session


def _record(qtbot, window: MainWindow, path: Path, seconds: float = 2.0) -> None:  # type: ignore[no-untyped-def]
    window.start_recording(path)
    assert window.record_button.isChecked()
    with qtbot.waitSignal(window.session.recording, timeout=5_000):  # a status while recording
        pass
    start = window.model.latest.sim_time_s if window.model.latest else 0.0
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.sim_time_s > start + seconds,
                    timeout=20_000)
    with qtbot.waitSignal(window.session.recording, timeout=10_000,
                          check_params_cb=lambda status: not status.active):
        window.stop_recording()
    assert not window.record_button.isChecked()


def test_record_then_replay_with_seek_and_rerun(qtbot, window: MainWindow, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "lab.mcap"
    _record(qtbot, window, path)
    assert "MB" in window.record_button.text()
    with open_session(path) as reader:
        assert reader.duration_s > 1.5
    window.open_session(path)
    qtbot.waitUntil(lambda: window.replay_bar.isVisible() and window.model.latest is not None
                    and window.model.latest.sim_time_s > 0.5, timeout=10_000)
    assert not window.teleop_panel.isEnabled() and not window.record_button.isEnabled()
    walls_x, _ = window.map.walls.getData()
    assert walls_x is not None and len(walls_x) > 0  # the recorded world name brings the walls back
    assert window.replay_bar.timeline.value() > 0
    with qtbot.waitSignal(window.session.run_complete, timeout=20_000):
        window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)  # as fast as possible
    assert window.replay_bar.play.text().endswith("Play")
    with qtbot.waitSignal(window.session.update_ready, timeout=5_000):
        window.session.send_seek(0.5)  # back into the session, paused: one frame shows where it landed
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.result.frame_index == 0,
                    timeout=5_000)
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        window.rerun()
    assert window.replay_path == path


def test_recording_text() -> None:
    status = RecordingStatus(Path("a.mcap"), 75.0, 3_400_000, 2250, 3, True)
    assert recording_text(status) == "● REC 1:15  3.4 MB  3 dropped"
    assert "failed" in recording_text(RecordingStatus(Path("a.mcap"), 1.0, 0, 0, 0, False, "disk full"))
