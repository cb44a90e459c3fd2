"""What the SlamDesk bundle contains and is called: one place for the spec, build.py, the .iss and the tests.

Imported by the PyInstaller spec (with installer/ on sys.path) and loaded by path in
tests/test_installer.py, so it needs nothing but the standard library.
"""

from __future__ import annotations

import importlib.util
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALLER_DIR = ROOT / "installer"
RESOURCES_DIR = ROOT / "resources"
ICON_ICO = RESOURCES_DIR / "icons" / "slamdesk.ico"
ICON_PNG = RESOURCES_DIR / "icons" / "slamdesk.png"
PACKAGES = ("app", "core", "drivers")
BUNDLE_NAME = "SlamDesk"  # the one-folder bundle: dist/SlamDesk/
CONTENTS_DIR = "_internal"  # PyInstaller 6's default: everything but the executables lives here
GUI_EXE = "SlamDesk"  # Start menu, desktop icon and .mcap files open this one (no console on Windows)
WINDOWS_CLI_EXE = "slamdesk-cli"  # a console twin on Windows for `slamdesk-cli sim ...` in a terminal
POSIX_EXE = "slamdesk"  # elsewhere one executable serves both: the terminal is always there

# Dynamically imported optional hardware backends: bundled only when installed on the build machine.
OPTIONAL_BACKENDS = ("freenect", "openni.openni2", "openni.nite2")

# Python packages the app never imports at run time. filterpy imports matplotlib only inside its
# plotting helpers; the rest are stdlib or Qt modules PyInstaller would otherwise follow.
EXCLUDES = (
    "tkinter", "_tkinter", "matplotlib", "IPython", "jedi", "PIL", "pytest", "hypothesis",
    "pyqtgraph.opengl", "pyqtgraph.examples", "pyqtgraph.jupyter", "OpenGL", "PyQt5", "PyQt6", "PySide2",
    "PySide6.QtNetwork", "PySide6.QtQml", "PySide6.QtQuick", "PySide6.QtQuickWidgets", "PySide6.QtQuick3D",
    "PySide6.QtWebEngineCore", "PySide6.QtWebEngineWidgets", "PySide6.QtWebEngineQuick", "PySide6.QtWebChannel",
    "PySide6.QtWebSockets", "PySide6.Qt3DCore", "PySide6.Qt3DRender", "PySide6.Qt3DExtras",
    "PySide6.QtMultimedia", "PySide6.QtMultimediaWidgets", "PySide6.QtPdf", "PySide6.QtPdfWidgets",
    "PySide6.QtCharts", "PySide6.QtDataVisualization", "PySide6.QtGraphs", "PySide6.QtBluetooth",
    "PySide6.QtSensors", "PySide6.QtSql", "PySide6.QtDesigner", "PySide6.QtHelp", "PySide6.QtUiTools",
    "PySide6.QtPositioning", "PySide6.QtLocation", "PySide6.QtSerialPort", "PySide6.QtNfc",
    "PySide6.QtRemoteObjects", "PySide6.QtScxml", "PySide6.QtStateMachine", "PySide6.QtTextToSpeech",
    "PySide6.QtSpatialAudio", "PySide6.QtHttpServer", "PySide6.QtConcurrent", "PySide6.QtPrintSupport",
    "PySide6.QtXml", "PySide6.QtAxContainer",
)
# Binaries (by a substring of their bundle path) that plugin hooks drag in although nothing uses them:
# the PDF and virtual-keyboard plugins need QtPdf/QtQuick; the TLS, VNC and TUIO-touch plugins QtNetwork.
DROP_BINARIES = (
    "Qt6Pdf", "qpdf", "Qt6Quick", "Qt6Qml", "qtvirtualkeyboard", "Qt6VirtualKeyboard", "Qt6Network",
    "plugins/tls/", "plugins\\tls\\", "qvnc", "qtuiotouchplugin", "Qt6WebEngine", "Qt6Multimedia", "Qt63D",
    "Qt6Designer",
)
SIZE_LIMIT_MB = 350


def read_version(pyproject: Path = ROOT / "pyproject.toml") -> str:
    """[project] version: the only place the version is written."""
    with pyproject.open("rb") as f:
        return str(tomllib.load(f)["project"]["version"])


def executables(platform: str) -> list[tuple[str, bool]]:
    """(name without .exe, console?) for each executable the bundle gets on `platform` (sys.platform)."""
    if platform == "win32":
        return [(GUI_EXE, False), (WINDOWS_CLI_EXE, True)]
    return [(POSIX_EXE, True)]


def exe_file(name: str, platform: str) -> str:
    return f"{name}.exe" if platform == "win32" else name


def cli_exe_file(platform: str) -> str:
    """The executable a terminal (and the smoke test) runs."""
    return exe_file(executables(platform)[-1][0], platform)


def resource_files() -> list[str]:
    """Every file under resources/, as a bundle-relative POSIX path (the bundle mirrors the repo)."""
    return sorted(f"{CONTENTS_DIR}/resources/{p.relative_to(RESOURCES_DIR).as_posix()}"
                  for p in RESOURCES_DIR.rglob("*") if p.is_file())


def expected_files(platform: str) -> list[str]:
    """Bundle-relative paths that must exist in the built bundle for `platform`."""
    exes = [exe_file(name, platform) for name, _ in executables(platform)]
    return exes + resource_files()


def project_modules(root: Path = ROOT) -> list[str]:
    """Dotted names of every module in app/, core/ and drivers/.

    The CLI imports its commands by name (importlib), so PyInstaller cannot see them. A file
    walk rather than collect_submodules: it also finds folders without __init__.py and
    imports nothing at build time.
    """
    names: list[str] = []
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if "__pycache__" in parts:
                continue
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def installed_optional_backends() -> list[str]:
    """The optional Kinect bindings importable here; a bundle carries only what its build machine has."""
    found = []
    for name in OPTIONAL_BACKENDS:
        try:
            if importlib.util.find_spec(name) is not None:
                found.append(name)
        except ModuleNotFoundError:  # the parent package (openni) is missing
            continue
    return found


def keep_binary(dest: str) -> bool:
    return not any(pattern in dest for pattern in DROP_BINARIES)


def folder_size_mb(folder: Path) -> float:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file() and not p.is_symlink()) / 1e6
