"""GUI responsiveness with the simulator + SLAM running at 30 Hz behind an offscreen window.

gui_fps: redraws per second of the window's ~30 Hz redraw timer (target >= 25).
gui_max_stall_ms: the longest gap between two firings of a 10 ms heartbeat
QTimer on the GUI thread (target <= 50), i.e. the worst the GUI froze.
gui_p99_stall_ms: the 99th percentile of those gaps (one bad hiccup vs a sluggish GUI).
gui_cpu_ms_per_redraw: CPU time of the GUI thread per redraw (drawing, painting, the
heartbeat itself): unlike the two above it hardly depends on how busy the machine is,
so it is the figure to compare GUI changes by. worker_fps: frames the worker processed
per second. load_1min: the machine's load average at the end (os.getloadavg), because
fps and stalls on a loaded machine say more about the machine than about the GUI.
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


def run(measure_s: float = MEASURE_S, world: str = "lab") -> dict[str, float]:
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
        window.connect_source(ConnectChoice("sim", world, 1))
        window.session.send_autopilot(load_drive("loop", world))  # moving, so the map keeps changing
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
        redraws0, start, cpu0 = window.redraws, time.perf_counter(), time.thread_time()
        frames0 = window.model.version
        _spin(measure_s)
        elapsed = time.perf_counter() - start
        cpu_s = time.thread_time() - cpu0
        redraws = window.redraws - redraws0
        frames = window.model.version - frames0
        heartbeat.stop()
        window.close()
    app.processEvents()
    ordered = sorted(gaps) or [0.0]
    return {"gui_fps": round(redraws / elapsed, 2), "gui_max_stall_ms": round(1e3 * ordered[-1], 2),
            "gui_p99_stall_ms": round(1e3 * ordered[int(0.99 * (len(ordered) - 1))], 2),
            "gui_cpu_ms_per_redraw": round(1e3 * cpu_s / max(1, redraws), 2),
            "worker_fps": round(frames / elapsed, 2), "load_1min": round(os.getloadavg()[0], 2)}


def _spin(seconds: float) -> None:
    """Run the Qt event loop for `seconds` of wall time."""
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


if __name__ == "__main__":
    import json

    print(json.dumps(run()))
