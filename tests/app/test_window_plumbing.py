"""Window plumbing: settings persistence, menus, dead-man, text entry keeps its keys, screenshot."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from PySide6.QtCore import QSettings, Qt

from app.commands import window as window_command
from app.window.main_window import MainWindow
from app.window.source import SimSource
from app.window.worker import SlamWorker
from core.params import SlamParams


def test_settings_remember_view_choices(qtbot, make_window, settings: QSettings) -> None:  # type: ignore[no-untyped-def]
    first = make_window(connect=False)
    first.map.follow.setChecked(True)
    first.teleop_panel.speed.setValue(35)
    first.close()
    assert settings.value("window/geometry") is not None
    second = make_window(connect=False)
    assert second.map.follow.isChecked()
    assert second.teleop.speed_mps == 0.35


def test_menus_exist_with_shortcuts(window: MainWindow) -> None:
    titles = [a.text().replace("&", "") for a in window.menuBar().actions()]
    assert titles == ["File", "View", "Robot", "SLAM", "Tools", "Help"]
    assert window.actions_by_name["estop"].shortcut().toString() == "Esc"
    assert window.actions_by_name["connect"].shortcut().toString() == "Ctrl+K"


def test_arrow_keys_in_a_spin_box_do_not_drive(qtbot, window: MainWindow) -> None:
    spin = window.params.editors["spikes.slope_diff_rad"].spin
    assert spin is not None
    spin.setFocus()
    qtbot.keyPress(spin, Qt.Key.Key_Up)
    assert window.teleop.held == frozenset()


def test_worker_dead_man_stops_without_fresh_commands() -> None:
    now = [100.0]
    worker = SlamWorker(lambda: SimSource(), SlamParams(), deadman_s=0.5, clock=lambda: now[0])
    worker.set_command(0.3, 0.0)
    now[0] += 0.4
    assert worker.effective_command() == (0.3, 0.0)
    now[0] += 0.2  # 0.6 s since the last command
    assert worker.effective_command() == (0.0, 0.0)
    worker.set_estop(True)
    worker.set_command(0.3, 0.0)
    assert worker.effective_command() == (0.0, 0.0)


def test_screenshot_command_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "shot.png"
    parser = argparse.ArgumentParser()
    window_command.add_arguments(parser)
    args = parser.parse_args(["--screenshot", str(out), "--seconds", "1"])
    assert window_command.run(args) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_application_icon_loads_at_every_size() -> None:
    from app.window.icon import app_icon

    sizes = {(s.width(), s.height()) for s in app_icon().availableSizes()}
    assert {(16, 16), (32, 32), (256, 256)} <= sizes


def test_the_status_bar_says_how_people_are_found(qtbot, window) -> None:  # type: ignore[no-untyped-def]
    qtbot.waitUntil(lambda: window.status.people.text() == "people: player index", timeout=5_000)
    from app.window.status import people_label

    assert people_label("segment") == "people: depth segmentation"


def test_export_writes_map_trajectories_landmarks_and_a_picture(qtbot, window, tmp_path) -> None:  # type: ignore[no-untyped-def]
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.result.grid is not None,
                    timeout=10_000)
    folder = tmp_path / "export"
    with qtbot.waitSignal(window.exported, timeout=10_000):
        assert window.export_to(folder)
    names = {p.name for p in folder.iterdir()}
    assert {"trajectory_est.tum", "trajectory_odom.tum", "landmarks.csv", "map.pgm", "map.yaml", "map.png",
            "map_view.png"} <= names
    lines = (folder / "trajectory_est.tum").read_text().splitlines()
    assert lines and len(lines[0].split()) == 8
    assert (folder / "map_view.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("source", [["--log", "intel.clf"], ["--session", "run.mcap"]])
def test_screenshot_refuses_a_log_or_session_it_would_not_show(tmp_path: Path, source: list[str]) -> None:
    parser = argparse.ArgumentParser()
    window_command.add_arguments(parser)
    args = parser.parse_args(["--screenshot", str(tmp_path / "shot.png"), *source])
    with pytest.raises(ValueError, match="simulated lab"):
        window_command.run(args)
    assert not (tmp_path / "shot.png").exists()
