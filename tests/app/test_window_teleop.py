"""Driving the simulated robot from the teleop panel and the keyboard."""

from __future__ import annotations

import math

from PySide6.QtCore import Qt

from app.window.main_window import MainWindow
from app.window.teleop import TeleopController


def _truth(window: MainWindow) -> tuple[float, float, float]:
    latest = window.model.latest
    assert latest is not None and latest.truth is not None
    return latest.truth.x_m, latest.truth.y_m, latest.truth.yaw_rad


def _stopped(window: MainWindow) -> bool:
    latest = window.model.latest
    return latest is not None and latest.command == (0.0, 0.0)


def test_pressing_forward_moves_the_robot_and_releasing_stops_it(qtbot, window: MainWindow) -> None:
    start = _truth(window)
    qtbot.mousePress(window.teleop_panel.buttons["forward"], Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: _truth(window)[0] - start[0] > 0.10, timeout=10_000)
    assert window.model.latest is not None and window.model.latest.command[0] > 0
    qtbot.mouseRelease(window.teleop_panel.buttons["forward"], Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: _stopped(window), timeout=5_000)
    # The body may coast for a frame; after that the truth pose must stay put.
    version = window.model.version
    qtbot.waitUntil(lambda: window.model.version > version + 3, timeout=5_000)
    here = _truth(window)
    version = window.model.version
    qtbot.waitUntil(lambda: window.model.version > version + 10, timeout=5_000)
    assert math.dist(here[:2], _truth(window)[:2]) < 1e-3


def test_keys_drive_while_held(qtbot, window: MainWindow) -> None:
    start = _truth(window)
    window.activateWindow()
    qtbot.keyPress(window, Qt.Key.Key_A)  # A = turn left
    qtbot.waitUntil(lambda: _truth(window)[2] - start[2] > 0.1, timeout=10_000)
    qtbot.keyRelease(window, Qt.Key.Key_A)
    qtbot.waitUntil(lambda: _stopped(window), timeout=5_000)
    assert window.teleop.held == frozenset()


def test_space_stops_and_emergency_stop_latches(qtbot, window: MainWindow) -> None:
    window.teleop.press("forward")
    qtbot.waitUntil(lambda: not _stopped(window), timeout=5_000)
    qtbot.keyPress(window, Qt.Key.Key_Space)
    qtbot.waitUntil(lambda: _stopped(window), timeout=5_000)
    window.estop_button.click()
    assert window.teleop.estop
    window.teleop.press("forward")  # ignored while latched
    assert window.teleop.current() == (0.0, 0.0)
    assert not window.teleop_panel.buttons["forward"].isEnabled()
    window.estop_button.click()
    assert not window.teleop.estop


def test_controller_combines_directions_and_heartbeats(qtbot) -> None:
    controller = TeleopController(speed_mps=0.2)
    with qtbot.waitSignal(controller.command) as first:
        controller.press("forward")
    assert first.args == [0.2, 0.0]
    controller.press("left")
    v, omega = controller.current()
    assert v == 0.2 and omega > 0
    # While held, the command repeats (the worker's dead-man needs fresh commands).
    with qtbot.waitSignals([controller.command, controller.command], timeout=1_000):
        pass
    with qtbot.waitSignal(controller.command) as last:
        controller.stop()
    assert last.args == [0.0, 0.0]
