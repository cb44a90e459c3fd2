"""Help > About: what is running, with versions an operator can paste into a bug report."""

from __future__ import annotations

import platform
from importlib import metadata

import numpy
import pyqtgraph
import PySide6
from PySide6.QtCore import qVersion


def version_of(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def about_text() -> str:
    rows = [
        ("SlamDesk", version_of("slamdesk")),
        ("Python", platform.python_version()),
        ("Qt", qVersion()),
        ("PySide6", PySide6.__version__),
        ("pyqtgraph", pyqtgraph.__version__),
        ("numpy", numpy.__version__),
        ("filterpy", version_of("filterpy")),
        ("Platform", platform.platform()),
    ]
    table = "".join(f"<tr><td><b>{name}</b></td><td>{value}</td></tr>" for name, value in rows)
    return ("<h3>SlamDesk</h3><p>Desktop SLAM for an iRobot Create carrying a Kinect: live depth, "
            f"spike landmarks, EKF map and teleop.</p><table>{table}</table>")
