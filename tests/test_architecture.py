"""The room rules of DESIGN.md: core never imports Qt, drivers or app; drivers never import app."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "core": ("PySide6", "PyQt5", "PyQt6", "pyqtgraph", "drivers", "app", "serial", "rosbags"),
    "drivers": ("app", "PySide6", "pyqtgraph"),
}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def violations(package: str, tree_root: Path = ROOT) -> list[str]:
    found = []
    for path in sorted((tree_root / package).rglob("*.py")):
        for name in imported_modules(path):
            top = name.split(".")[0]
            if top in FORBIDDEN[package]:
                found.append(f"{path.relative_to(tree_root)} imports {name}")
    return found


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_room_rules_hold(package: str) -> None:
    assert violations(package) == []


def test_the_check_catches_a_violation(tmp_path: Path) -> None:
    (tmp_path / "core").mkdir()
    (tmp_path / "core" / "bad.py").write_text("from PySide6.QtCore import QObject\nimport drivers.sim\n")
    expected = ["core/bad.py imports PySide6.QtCore", "core/bad.py imports drivers.sim"]
    assert sorted(violations("core", tmp_path)) == expected
