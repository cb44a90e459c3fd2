"""The installer: the Inno Setup script against the bundle layout and pyproject.toml, the icon, and
(marked slow_build) a real PyInstaller bundle whose executable runs the simulator and renders the window.

The .iss cannot be compiled here (Inno Setup is Windows-only), so these tests check what a
reader can: every file it names is in the Windows bundle layout, and its version is the
pyproject.toml one with no copy of its own.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALLER = ROOT / "installer"
ISS = INSTALLER / "slamdesk.iss"


def _load(name: str) -> ModuleType:
    # installer/ is no package of the project: load its modules by path, with installer/ importable for build.py.
    if str(INSTALLER) not in sys.path:
        sys.path.insert(0, str(INSTALLER))
    spec = importlib.util.spec_from_file_location(f"slamdesk_installer_{name}", INSTALLER / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


layout = _load("layout")
build = _load("build")


def pyproject_version() -> str:
    return str(tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"])


def iss_text() -> str:
    return ISS.read_text(encoding="utf-8")


def iss_defines(text: str) -> dict[str, str]:
    return dict(re.findall(r'^\s*#define\s+(\w+)\s+"([^"]*)"', text, flags=re.MULTILINE))


def expand(value: str, defines: dict[str, str]) -> str:
    return re.sub(r"\{#(\w+)\}", lambda m: defines[m.group(1)], value)


def iss_section(text: str, name: str) -> list[str]:
    lines, current = [], None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("[") and line.endswith("]"):
            current = line[1:-1]
        elif current == name and line and not line.startswith((";", "#")):
            lines.append(line)
    return lines


def iss_params(line: str) -> dict[str, str]:
    """`Name: "value"; Flags: a b` -> {"Name": "value", "Flags": "a b"} ("" inside quotes is one quote)."""
    params = {}
    for match in re.finditer(r'(\w+):\s*("(?:[^"]|"")*"|[^;]*)', line):
        value = match.group(2).strip()
        if value.startswith('"'):
            value = value[1:-1].replace('""', '"')
        params[match.group(1)] = value
    return params


def iss_setup(text: str) -> dict[str, str]:
    return dict(line.split("=", 1) for line in iss_section(text, "Setup"))


def test_version_lives_only_in_pyproject(tmp_path: Path) -> None:
    text, version = iss_text(), pyproject_version()
    assert layout.read_version() == version
    setup = iss_setup(text)
    assert setup["AppVersion"] == "{#AppVersion}"
    assert "AppVersion" not in iss_defines(text)  # no literal copy in the script
    assert not re.search(r"\d+\.\d+\.\d+", text), "the .iss must not spell out a version"
    include = build.write_version_include(version, tmp_path / "version.iss")
    defines = iss_defines(include.read_text(encoding="utf-8"))
    assert defines == {"AppVersion": version}
    assert expand(setup["OutputBaseFilename"], {**iss_defines(text), **defines}) == f"SlamDesk-{version}-setup"
    # The .iss includes exactly the file build.py writes.
    assert build.VERSION_ISS == INSTALLER / "build" / "version.iss"
    assert 'AddBackslash(SourcePath) + "build\\version.iss"' in text


def test_every_file_the_iss_names_is_in_the_windows_bundle() -> None:
    text = iss_text()
    defines = {**iss_defines(text), "AppVersion": pyproject_version()}
    expanded = expand(text, defines)
    in_app = {m.replace("\\", "/") for m in re.findall(r"\{app\}\\([^\",;]+?)(?:,\d+)?(?=[\"\s;]|$)", expanded,
                                                        flags=re.MULTILINE)}
    assert {"SlamDesk.exe"} <= in_app
    assert in_app <= set(layout.expected_files("win32")), in_app - set(layout.expected_files("win32"))
    sources = [iss_params(expand(line, defines))["Source"] for line in iss_section(text, "Files")]
    assert len(sources) == 1 and sources[0].endswith("\\*")
    # The whole bundle folder, which is where build.py puts it by default.
    assert build.parse_args([]).dist / layout.BUNDLE_NAME == INSTALLER / sources[0][:-2].replace("\\", "/")
    assert (INSTALLER / iss_setup(text)["SetupIconFile"].replace("\\", "/")).resolve() == layout.ICON_ICO
    assert layout.ICON_ICO.is_file()


def test_iss_installs_per_user_with_shortcuts_uninstaller_and_mcap_association() -> None:
    text = iss_text()
    setup = iss_setup(text)
    assert setup["PrivilegesRequired"] == "lowest"
    assert setup["DefaultDirName"].startswith("{autopf}")  # {autopf} is %LOCALAPPDATA%\Programs when per user
    assert setup.get("Uninstallable", "yes") == "yes" and setup["UninstallDisplayIcon"] == "{app}\\{#AppExe}"
    icons = [iss_params(line) for line in iss_section(text, "Icons")]
    assert any(i["Name"].startswith("{group}\\") and i["Filename"] == "{app}\\{#AppExe}" for i in icons)
    assert any(i["Filename"] == "{uninstallexe}" for i in icons)
    desktop = [i for i in icons if i["Name"].startswith("{autodesktop}")]
    assert len(desktop) == 1 and desktop[0]["Tasks"] == "desktopicon"
    tasks = {t["Name"]: t for t in map(iss_params, iss_section(text, "Tasks"))}
    assert "unchecked" in tasks["desktopicon"]["Flags"]
    registry = [iss_params(line) for line in iss_section(text, "Registry")]
    assert {r["Root"] for r in registry} == {"HKA"}  # HKA = HKCU for a per-user install: no admin rights
    assert any(r["Subkey"] == "Software\\Classes\\.mcap" for r in registry)
    command = next(r["ValueData"] for r in registry if r["Subkey"].endswith("shell\\open\\command"))
    assert command == '"{app}\\{#AppExe}" --session "%1"'


def test_committed_icons_are_what_make_icon_draws(tmp_path: Path) -> None:
    from PIL import Image

    make_icon = _load("make_icon")
    make_icon.write_icons(tmp_path)
    for name in ("slamdesk.png", "slamdesk.svg"):
        committed, fresh = layout.RESOURCES_DIR / "icons" / name, tmp_path / name
        if name.endswith(".png"):
            assert Image.open(committed).tobytes() == Image.open(fresh).tobytes(), "run python installer/make_icon.py"
        else:
            assert committed.read_text(encoding="utf-8") == fresh.read_text(encoding="utf-8")
    with Image.open(layout.ICON_ICO) as ico:
        assert {(16, 16), (32, 32), (48, 48), (256, 256)} <= set(ico.info["sizes"])
    with Image.open(layout.ICON_PNG) as png:
        assert png.size == (256, 256) and png.mode == "RGBA"


def test_qt_reads_every_icon_size(qapp: object) -> None:
    from PySide6.QtCore import QSize
    from PySide6.QtGui import QIcon

    sizes = QIcon(str(layout.ICON_ICO)).availableSizes()  # what the window and the taskbar get
    assert {QSize(s, s) for s in (16, 24, 32, 48, 256)} <= set(sizes)
    assert not QIcon(str(layout.RESOURCES_DIR / "icons" / "slamdesk.svg")).pixmap(64, 64).isNull()


def test_bundle_modules_cover_the_lazily_imported_commands() -> None:
    from app import cli

    modules = set(layout.project_modules())
    named = {module for module, _ in cli.COMMANDS.values()} | {cli.WINDOW_MODULE}
    existing = {m for m in named if (ROOT / (m.replace(".", "/") + ".py")).is_file()}
    assert cli.WINDOW_MODULE in existing and "app.commands.sim" in existing
    assert existing <= modules
    assert {"app.cli", "core.ekf", "drivers.sim.world", "drivers.sim.serial_link"} <= modules


# --- the real bundle: minutes of CPU, so outside the default suite ------------------------------------------------

needs_pyinstaller = pytest.mark.skipif(importlib.util.find_spec("PyInstaller") is None, reason="PyInstaller absent")


@pytest.fixture(scope="module")
def bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dist = tmp_path_factory.mktemp("dist")
    # The work folder stays installer/build (git-ignored) so a second run reuses PyInstaller's analysis.
    # A bundle with problems (size) is still run: test_bundle_layout_and_size reports those.
    build.main(["--dist", str(dist)])
    return dist / layout.BUNDLE_NAME


def run_bundle(bundle: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    exe = bundle / layout.cli_exe_file(sys.platform)
    return subprocess.run([str(exe), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.slow_build
@needs_pyinstaller
@pytest.mark.timeout(2400)
def test_bundle_layout_and_size(bundle: Path) -> None:
    assert build.check_bundle(bundle) == []
    assert layout.folder_size_mb(bundle) < layout.SIZE_LIMIT_MB
    internal = bundle / layout.CONTENTS_DIR
    assert (internal / "resources" / "worlds" / "lab.toml").is_file()
    assert (internal / "resources" / "icons" / "slamdesk.ico").is_file()
    assert not (internal / "matplotlib").exists() and not (internal / "tkinter").exists()
    assert not list(internal.rglob("*WebEngine*")) and not list(internal.rglob("*Qt6Quick*"))


@pytest.mark.slow_build
@needs_pyinstaller
@pytest.mark.timeout(2400)
def test_bundle_runs_the_simulator_headless(bundle: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = run_bundle(bundle, "sim", "--world", "lab", "--drive", "square", "--seconds", "5", "--out", str(out),
                        cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["frames"] == 150 and metrics["landmarks"] >= 1
    assert json.loads(result.stdout.strip().splitlines()[-1])["frames"] == 150


@pytest.mark.slow_build
@needs_pyinstaller
@pytest.mark.timeout(2400)
def test_bundle_renders_the_window_offscreen(bundle: Path, tmp_path: Path) -> None:
    shot = tmp_path / "window.png"
    result = run_bundle(bundle, "--screenshot", str(shot), "--seconds", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert shot.stat().st_size > 20_000  # a real window, not an empty image
