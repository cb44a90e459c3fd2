"""File > Export: the map (PGM + YAML + PNG), the trajectories (TUM), the landmarks (CSV) and a picture
of the map view, written to one folder off the GUI thread."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QBuffer, QByteArray, QIODevice
from PySide6.QtWidgets import QWidget

from app.window.file_io import run_in_pool
from app.window.model import SessionModel
from drivers import export


def map_view_png(view: QWidget) -> bytes:
    """The map view as PNG bytes: grabbing must happen on the GUI thread, writing need not."""
    data = QByteArray()
    buffer = QBuffer(data)
    buffer.open(QIODevice.OpenModeFlag.WriteOnly)
    view.grab().save(buffer, "PNG")
    return bytes(data.data())


def export_session(model: SessionModel, view: QWidget, folder: Path, on_done: Callable[[list[str]], None],
                   on_failed: Callable[[str], None]) -> bool:
    """Start writing everything the window knows to `folder`; False when there is nothing to export yet."""
    latest = model.latest
    if latest is None:
        return False
    result = latest.result
    picture = map_view_png(view)
    stamps, slam, odom = model.stamped_poses()

    def write() -> list[str]:
        folder.mkdir(parents=True, exist_ok=True)
        written = ["trajectory_est.tum", "trajectory_odom.tum", "landmarks.csv", "map_view.png"]
        export.write_tum(folder / "trajectory_est.tum", stamps, slam)
        export.write_tum(folder / "trajectory_odom.tum", stamps, odom)
        export.write_landmarks_csv(folder / "landmarks.csv", result.landmarks)
        (folder / "map_view.png").write_bytes(picture)
        if result.grid is not None:
            export.write_map(folder / "map", result.grid)
            written += ["map.pgm", "map.yaml", "map.png"]
        return written

    run_in_pool(write, on_done, on_failed)
    return True
