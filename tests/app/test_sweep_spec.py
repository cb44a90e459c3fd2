"""Sweep specs: every mistake is a ValueError naming the spec file and the key; random samples are seeded."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.sweep.spec import SimInput, load_spec

SIM = '[[inputs]]\nkind = "sim"\nseconds = 2\nseeds = [1, 2]\n'


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_grid_spec_expands_lists_and_ranges(tmp_path: Path) -> None:
    spec = load_spec(write(tmp_path, SIM + '[grid]\nspikes.slope_diff_rad = [0.6, 1.0]\n'
                                          '"association.cap_m" = { lo = 0.1, hi = 0.5, num = 3 }\n'
                                          'association.min_sightings = { lo = 2, hi = 4, step = 1 }\n'))
    assert [a.name for a in spec.axes] == ["spikes.slope_diff_rad", "association.cap_m", "association.min_sightings"]
    assert spec.axes[1].values == (0.1, 0.3, 0.5)
    assert spec.axes[2].values == (2, 3, 4) and all(isinstance(v, int) for v in spec.axes[2].values)
    assert len(spec.settings) == 18 and spec.runs == 36
    assert spec.inputs == (SimInput("lab", "loop", 2.0, 1), SimInput("lab", "loop", 2.0, 2))
    assert spec.settings[0] == (("spikes.slope_diff_rad", 0.6), ("association.cap_m", 0.1),
                                ("association.min_sightings", 2))


@pytest.mark.parametrize(("body", "named", "reason"), [
    ('[grid]\nspikes.slope = [1.0]\n', "grid.spikes.slope", "unknown parameter"),
    ('[grid]\nnosuch.thing = [1.0]\n', "grid.nosuch.thing", "unknown parameter"),
    ('[grid]\nspikes.slope_diff_rad = [0.6, 5.0]\n', "grid.spikes.slope_diff_rad", "outside [0.05, 3.1]"),
    ('[grid]\nspikes.slope_diff_rad = { lo = 1.0, hi = 0.5, num = 3 }\n', "grid.spikes.slope_diff_rad", "above hi"),
    ('[grid]\nspikes.slope_diff_rad = { lo = 0.5, hi = 1.0 }\n', "grid.spikes.slope_diff_rad", "num and step"),
    ('[grid]\nassociation.min_sightings = [2.5]\n', "grid.association.min_sightings", "integer"),
    ('[grid]\nassociation.gate = ["radius", "nearest"]\n', "grid.association.gate", "not one of"),
    ('[grid]\nspikes.slope_diff_rad = []\n', "grid.spikes.slope_diff_rad", "empty"),
    ('[random]\nsamples = 4\nspikes.slope_diff_rad = { lo = 0.1, hi = 9.0 }\n', "random.spikes.slope_diff_rad",
     "outside"),
    ('[random]\nspikes.slope_diff_rad = { lo = 0.1, hi = 1.0 }\n', "random.samples", "whole number"),
    ('[grid]\ndepth.band_floor_m = [0.05, 1.0]\ndepth.band_ceiling_m = [0.5]\n', "grid: the setting "
     "depth.band_floor_m=1.0, depth.band_ceiling_m=0.5", "must be above"),
    ('[sweep]\nbackends = ["ekf", "gmapping"]\n', "sweep.backends", "unknown backend 'gmapping'"),
    ('[sweep]\nmetrik = "x"\n', "sweep.metrik", "unknown key"),
    ('[sweep]\ngoal = "best"\n', "sweep.goal", "'min' or 'max'"),
    ('[grids]\n', "grids", "unknown key"),
])
def test_bad_spec_names_the_file_and_key(tmp_path: Path, body: str, named: str, reason: str) -> None:
    path = write(tmp_path, SIM + body)
    with pytest.raises(ValueError) as caught:
        load_spec(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {named}")
    assert reason in message


@pytest.mark.parametrize(("inputs", "named", "reason"), [
    ('[[inputs]]\nkind = "sim"\nworld = "moon"\n', "inputs[0]", "unknown world 'moon'"),
    ('[[inputs]]\nkind = "sim"\nseconds = -1\n', "inputs[0].seconds", "positive"),
    ('[[inputs]]\nkind = "sim"\nseeds = [1, "two"]\n', "inputs[0].seeds", "whole numbers"),
    ('[[inputs]]\nkind = "video"\n', "inputs[0].kind", "expected one of"),
    ('[[inputs]]\nkind = "session"\npath = "missing.mcap"\n', "inputs[0].path", "not found"),
    ('[[inputs]]\nkind = "log"\npath = "*.clf"\n', "inputs[0].path", "no file matches"),
    ('[[inputs]]\nkind = "session"\npath = "a.mcap"\nspeed = 2\n', "inputs[0].speed", "unknown key"),
    ('[sweep]\n', "inputs", "at least one"),
])
def test_bad_inputs_are_named(tmp_path: Path, inputs: str, named: str, reason: str) -> None:
    (tmp_path / "a.mcap").write_bytes(b"")
    path = write(tmp_path, inputs)
    with pytest.raises(ValueError) as caught:
        load_spec(path)
    assert str(caught.value).startswith(f"{path}: {named}")
    assert reason in str(caught.value)


def test_file_inputs_resolve_against_the_spec_and_globs_expand(tmp_path: Path) -> None:
    for name in ("b.mcap", "a.mcap"):
        (tmp_path / name).write_bytes(b"x")
    spec = load_spec(write(tmp_path, '[[inputs]]\nkind = "session"\npath = "*.mcap"\nstart = 1.5\n'))
    assert [Path(i.path).name for i in spec.inputs] == ["a.mcap", "b.mcap"]
    assert all(Path(i.path).is_absolute() and dict(i.options) == {"start": 1.5} for i in spec.inputs)  # type: ignore[union-attr]


def test_random_samples_are_seeded_and_in_range(tmp_path: Path) -> None:
    body = ('[random]\nsamples = 6\nseed = {seed}\nspikes.slope_diff_rad = {{ lo = 0.5, hi = 1.5 }}\n'
            'association.min_sightings = {{ lo = 1, hi = 5 }}\nassociation.gate = ["radius", "mahalanobis"]\n')
    first = load_spec(write(tmp_path, SIM + body.format(seed=3)))
    again = load_spec(write(tmp_path, SIM + body.format(seed=3)))
    other = load_spec(write(tmp_path, SIM + body.format(seed=4)))
    assert first.mode == "random" and len(first.settings) == 6
    assert first.settings == again.settings != other.settings
    for setting in first.settings:
        values = dict(setting)
        assert 0.5 <= values["spikes.slope_diff_rad"] <= 1.5  # type: ignore[operator]
        assert values["association.min_sightings"] in range(1, 6)
        assert values["association.gate"] in ("radius", "mahalanobis")


def test_example_spec_loads() -> None:
    spec = load_spec(Path(__file__).resolve().parents[2] / "resources" / "sweeps" / "example.toml")
    assert spec.runs >= 4 and len(spec.axes) == 2
