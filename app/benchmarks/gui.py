"""GUI responsiveness with the simulator + SLAM running at 30 Hz behind an offscreen window.

gui_fps: redraws per second of the window's ~30 Hz redraw timer (target >= 25).
gui_max_stall_ms: the longest gap between two firings of a 10 ms heartbeat
QTimer on the GUI thread (target <= 50), i.e. the worst the GUI froze.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

WARMUP_S = 1.0
MEASURE_S = 5.0
HEARTBEAT_MS = 10


def run(measure_s: float = MEASURE_S) -> dict[str, float]:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtCore import QSettings, Qt, QTimer
    from PySide6.QtWidgets import QApplication

    from app.window.connect_dialog import ConnectChoice
    from app.window.main_window import MainWindow
    from drivers.sim.drive_script import load_drive

    app = QApplication.instance() or QApplication(sys.argv[:1])
    with tempfile.TemporaryDirectory() as scratch:
        settings = QSettings(str(Path(scratch) / "bench.ini"), QSettings.Format.IniFormat)
        window = MainWindow(settings, tick_interval_ms=33)
        window.resize(1600, 1000)
        window.show()
        window.connect_source(ConnectChoice("sim", "lab", 1))
        window.session.send_autopilot(load_drive("loop"))  # moving, so the map keeps changing
        gaps: list[float] = []
        last = [time.perf_counter()]

        def beat() -> None:
            now = time.perf_counter()
            gaps.append(now - last[0])
            last[0] = now

        heartbeat = QTimer()
        heartbeat.setTimerType(Qt.TimerType.PreciseTimer)
        heartbeat.setInterval(HEARTBEAT_MS)
        heartbeat.timeout.connect(beat)
        _spin(WARMUP_S)
        heartbeat.start()
        last[0] = time.perf_counter()
        redraws0, start = window.redraws, time.perf_counter()
        _spin(measure_s)
        elapsed = time.perf_counter() - start
        redraws = window.redraws - redraws0
        heartbeat.stop()
        window.close()
    app.processEvents()
    return {"gui_fps": round(redraws / elapsed, 2), "gui_max_stall_ms": round(1e3 * max(gaps, default=0.0), 2)}


def _spin(seconds: float) -> None:
    """Run the Qt event loop for `seconds` of wall time."""
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


if __name__ == "__main__":
    import json

    print(json.dumps(run()))
