# PyInstaller spec for the SlamDesk one-folder bundle. Run through installer/build.py, which sets
# the output folders and checks the result; `pyinstaller installer/slamdesk.spec` works too.
# -*- mode: python -*-
import sys
from pathlib import Path

sys.path.insert(0, SPECPATH)  # noqa: F821 - SPECPATH is defined by PyInstaller
import layout  # noqa: E402
from PyInstaller.utils.hooks import collect_submodules  # noqa: E402

# pyserial imports URL handlers (socket:// for the simulator's robot link) by name.
hidden = layout.project_modules() + collect_submodules("serial.urlhandler") + layout.installed_optional_backends()

a = Analysis(  # noqa: F821
    [str(layout.INSTALLER_DIR / "slamdesk_main.py")],
    pathex=[str(layout.ROOT)],
    # resources/ goes beside the packages, as in the repo, so Path(__file__).parents[2] / "resources" resolves.
    datas=[(str(layout.RESOURCES_DIR), "resources")],
    hiddenimports=hidden,
    excludes=list(layout.EXCLUDES),
    noarchive=False,
    optimize=0,  # keep asserts and docstrings: argparse help text comes from docstrings
)
dropped = [entry[0] for entry in a.binaries if not layout.keep_binary(entry[0])]
a.binaries = [entry for entry in a.binaries if layout.keep_binary(entry[0])]
print(f"slamdesk.spec: dropped {len(dropped)} unused binaries: {', '.join(sorted(dropped))}")

pyz = PYZ(a.pure)  # noqa: F821
icon = str(layout.ICON_ICO)
exes = [
    EXE(  # noqa: F821
        pyz, a.scripts, [], exclude_binaries=True, name=name, console=console, icon=icon,
        debug=False, strip=False, upx=False,  # UPX breaks Qt plugins and trips virus scanners
    )
    for name, console in layout.executables(sys.platform)
]
COLLECT(*exes, a.binaries, a.datas, strip=False, upx=False, name=layout.BUNDLE_NAME)  # noqa: F821
