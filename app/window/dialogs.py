"""Modal questions and QSettings persistence, kept out of the main window class.

QSettings holds only window geometry/state and last choices (DESIGN); the
parameters themselves live in TOML files the operator chooses.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QByteArray
from PySide6.QtWidgets import QDialog, QFileDialog, QMessageBox, QWidget

from app.window.about import about_text
from app.window.connect_dialog import HARDWARE_UNAVAILABLE, ConnectChoice, ConnectDialog

if TYPE_CHECKING:
    from app.window.main_window import MainWindow

__all__ = ["HARDWARE_UNAVAILABLE"]
ORGANISATION = "SlamDesk"
APPLICATION = "SlamDesk"
TOML_FILTER = "Parameters (*.toml);;All files (*)"


def restore_window(window: MainWindow) -> None:
    s = window.settings
    geometry = s.value("window/geometry")
    if isinstance(geometry, QByteArray):
        window.restoreGeometry(geometry)
    state = s.value("window/state")
    if isinstance(state, QByteArray):
        window.restoreState(state)
    window.map.follow.setChecked(_bool(s.value("view/follow", False)))
    window.map.show_truth.setChecked(_bool(s.value("view/truth", True)))
    window.map.show_grid.setChecked(_bool(s.value("view/grid", True)))
    opacity = s.value("view/grid_opacity")
    if opacity is not None:
        window.map.grid_opacity.setValue(int(opacity))  # type: ignore[call-overload]
    speed = s.value("teleop/speed_cm_s")
    if speed is not None:
        window.teleop_panel.speed.setValue(int(speed))  # type: ignore[call-overload]


def save_window(window: MainWindow) -> None:
    s = window.settings
    s.setValue("window/geometry", window.saveGeometry())
    s.setValue("window/state", window.saveState())
    s.setValue("view/follow", window.map.follow.isChecked())
    s.setValue("view/truth", window.map.show_truth.isChecked())
    s.setValue("view/grid", window.map.show_grid.isChecked())
    s.setValue("view/grid_opacity", window.map.grid_opacity.value())
    s.setValue("teleop/speed_cm_s", window.teleop_panel.speed.value())
    s.sync()


def _bool(value: object) -> bool:
    return value is True or str(value).lower() in ("true", "1")


def ask_connect(window: MainWindow, last: ConnectChoice) -> ConnectChoice | None:
    dialog = ConnectDialog(last, window)
    if dialog.exec() != QDialog.DialogCode.Accepted:
        return None
    choice = dialog.choice()
    if choice.kind == "hardware":
        QMessageBox.information(window, "Hardware unavailable", HARDWARE_UNAVAILABLE)
    return choice


def _last_dir(window: MainWindow) -> str:
    return str(window.settings.value("files/params_dir", str(Path.home())))


def ask_open_params(window: MainWindow) -> Path | None:
    name, _ = QFileDialog.getOpenFileName(window, "Load parameters", _last_dir(window), TOML_FILTER)
    return _remember(window, name)


def ask_save_params(window: MainWindow) -> Path | None:
    name, _ = QFileDialog.getSaveFileName(window, "Save parameters", _last_dir(window), TOML_FILTER)
    return _remember(window, name)


def _remember(window: MainWindow, name: str) -> Path | None:
    if not name:
        return None
    path = Path(name)
    window.settings.setValue("files/params_dir", str(path.parent))
    return path


def ask_save_image(parent: QWidget) -> Path | None:
    name, _ = QFileDialog.getSaveFileName(parent, "Save window image", str(Path.home() / "slamdesk.png"),
                                          "PNG image (*.png)")
    return Path(name) if name else None


def ask_export_folder(parent: QWidget) -> Path | None:
    name = QFileDialog.getExistingDirectory(parent, "Export map, trajectories and landmarks to", str(Path.home()))
    return Path(name) if name else None


SESSION_FILTER = "Sessions (*.mcap);;All files (*)"


def _sessions_dir(window: MainWindow) -> str:
    return str(window.settings.value("files/sessions_dir", str(Path.home())))


def ask_record_path(window: MainWindow) -> Path | None:
    name, _ = QFileDialog.getSaveFileName(window, "Record session", _sessions_dir(window), SESSION_FILTER)
    return _remember_session(window, name, ".mcap")


def ask_open_session(window: MainWindow) -> Path | None:
    name, _ = QFileDialog.getOpenFileName(window, "Open session for replay", _sessions_dir(window), SESSION_FILTER)
    return _remember_session(window, name, "")


def _remember_session(window: MainWindow, name: str, suffix: str) -> Path | None:
    if not name:
        return None
    path = Path(name)
    if suffix and not path.suffix:
        path = path.with_suffix(suffix)
    window.settings.setValue("files/sessions_dir", str(path.parent))
    return path


def show_about(parent: QWidget) -> None:
    QMessageBox.about(parent, "About SlamDesk", about_text())
