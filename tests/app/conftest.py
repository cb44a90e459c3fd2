"""Fixtures for the window tests: offscreen Qt, throwaway settings, a fast simulator window."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from collections.abc import Callable, Iterator  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
from PySide6.QtCore import QSettings  # noqa: E402

from app.window.connect_dialog import ConnectChoice  # noqa: E402
from app.window.main_window import MainWindow, SourceChooser, default_sources  # noqa: E402

FAST_TICK_MS = 1  # tests run the simulator faster than real time


@pytest.fixture
def settings(tmp_path: Path) -> QSettings:
    """An INI file under tmp_path: tests never touch the operator's settings."""
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


WindowFactory = Callable[..., MainWindow]


@pytest.fixture
def make_window(qtbot, settings: QSettings) -> Iterator[WindowFactory]:  # type: ignore[no-untyped-def]
    """Builds windows on the temporary settings; every one is closed (robot stopped) afterwards."""
    made: list[MainWindow] = []

    def build(sources: SourceChooser = default_sources, connect: bool = True, world: str = "lab") -> MainWindow:
        window = MainWindow(settings, tick_interval_ms=FAST_TICK_MS, sources=sources)
        qtbot.addWidget(window)
        window.show()
        made.append(window)
        if connect:
            with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
                window.connect_source(ConnectChoice("sim", world, 1))
        return window

    yield build
    for window in made:
        window.close()


@pytest.fixture
def window(make_window: WindowFactory) -> MainWindow:
    return make_window()
