"""The application icon from resources/icons/, beside the packages (also inside the PyInstaller bundle)."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtGui import QIcon

ICONS_DIR = Path(__file__).resolve().parents[2] / "resources" / "icons"


def app_icon() -> QIcon:
    """Every size from 16 to 256 px from the .ico; the PNG if this Qt has no ICO reader."""
    icon = QIcon(str(ICONS_DIR / "slamdesk.ico"))
    return icon if icon.availableSizes() else QIcon(str(ICONS_DIR / "slamdesk.png"))
