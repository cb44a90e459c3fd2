from __future__ import annotations

from pathlib import Path

import pytest

from drivers.sim.drive_script import DriveScriptError, compile_drive, load_drive
from drivers.sim.world import WorldError, available_worlds, compile_world, load_world


def test_shipped_worlds_load() -> None:
    assert {"lab", "corridor", "featureless-room"} <= set(available_worlds())
    lab = load_world("lab")
    assert lab.people and lab.segments.glass.any()
    assert len(lab.spike_truth_xy_m) >= 30
    heights = set(lab.segments.z_max_m.round(2))
    assert {0.19, 0.39} <= heights  # the two low boxes
    corridor = load_world("corridor")
    assert corridor.segments.xy1[:, 0].max() == pytest.approx(13.5, abs=0.5)


BASE = {"start": {"x_m": 0, "y_m": 0}, "wall": [{"points": [[0, 0], [1, 0]]}]}


@pytest.mark.parametrize(("tree", "message"), [
    ({"start": {"x_m": 0, "y_m": 0}}, "a world needs at least one wall"),
    ({"wall": [{"points": [[0, 0], [1, 0]]}]}, "start: missing table"),
    ({**BASE, "pillar": [{"center": [1, 1], "size_m": -1}]},
     r"pillar\[0\].size_m: expected a positive number"),
    ({"start": {"x_m": 0, "y_m": 0}, "wall": [{"points": [[0, 0]]}]}, r"wall\[0\].points"),
    ({**BASE, "person": [{"player": 9, "path": [[0, 0], [1, 1]]}]},
     r"person\[0\].player"),
    ({**BASE, "sofa": []}, "sofa: unknown key"),
])
def test_bad_world_names_the_key(tree: dict, message: str) -> None:
    with pytest.raises(WorldError, match=message):
        compile_world(tree, "test.toml")


def test_toml_syntax_error_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text('name = "x"\n[start\n')
    with pytest.raises(WorldError, match=r"broken.toml: .*line 2"):
        load_world(path)


def test_unknown_world_lists_the_known_ones() -> None:
    with pytest.raises(WorldError, match="unknown world 'mars'.*lab"):
        load_world("mars")


def test_collision_and_people() -> None:
    lab = load_world("lab")
    assert lab.collides(0.1, 2.5, 0.17)  # against the west wall
    assert not lab.collides(lab.start.x_m, lab.start.y_m, 0.17)
    p0, p1 = lab.people[0].position_at(0.0), lab.people[0].position_at(2.0)
    assert p0 != p1


def test_drive_scripts() -> None:
    loop = load_drive("loop")
    assert loop.path_length_m >= 30.0
    rotate = load_drive("rotate")
    assert rotate.path_length_m == 0.0
    assert sum(abs(s.omega_radps) * s.duration_s for s in rotate.segments) >= 3 * 6.28
    assert loop.command_at(1e9) == (0.0, 0.0)
    with pytest.raises(DriveScriptError, match=r"steps\[1\]: unknown step 'jump'"):
        compile_drive({"steps": [{"forward_m": 1}, {"jump": 2}]}, "bad.toml")
    with pytest.raises(DriveScriptError, match=r"steps\[0\].forward_m: expected a finite number"):
        compile_drive({"steps": [{"forward_m": float("nan")}]}, "bad.toml")
