"""Headless rendering: run the simulator N simulated seconds, then grab the window to a PNG."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from PySide6.QtCore import QEventLoop, QSettings, QTimer
from PySide6.QtWidgets import QApplication

from app.window.connect_dialog import ConnectChoice
from app.window.main_window import MainWindow
from core.params import SlamParams
from drivers.sim.drive_script import load_drive

log = logging.getLogger(__name__)


def render_after(scratch: Path, out: Path, seconds: float, world: str, seed: int, drive: str,
                 params: object, size: tuple[int, int] = (1600, 1000)) -> tuple[bool, str]:
    """Run as fast as the simulator allows (tick interval 0) and save the window; (ok, reason)."""
    script = load_drive(drive, world)  # the world's own script (the lab's loop leaves smaller rooms)
    settings = QSettings(str(scratch / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings, params if isinstance(params, SlamParams) else None, tick_interval_ms=0)
    window.resize(*size)
    window.show()
    loop = QEventLoop()
    outcome: dict[str, str] = {}
    window.session.run_complete.connect(loop.quit)

    def stop_with(reason: str) -> None:
        outcome.setdefault("error", reason)
        loop.quit()

    window.session.failed.connect(stop_with)
    if not window.connect_source(ConnectChoice("sim", world, seed), stop_at_s=seconds):
        return False, "the simulator is not available"
    window.session.send_autopilot(script)  # queued: the worker takes it before its first tick
    guard = QTimer()
    guard.setSingleShot(True)
    guard.timeout.connect(lambda: stop_with("timed out"))
    guard.start(int(1000 * (30.0 + 2.0 * seconds)))
    started = time.perf_counter()
    loop.exec()
    QApplication.processEvents()  # deliver the last queued updates before drawing
    log.info("simulated %.1f s in %.1f s wall", seconds, time.perf_counter() - started)
    try:
        if "error" in outcome:
            return False, outcome["error"]
        if not window.save_screenshot(out):
            return False, f"could not write {out}"
        return True, ""
    finally:
        window.close()
