from __future__ import annotations

import math
from pathlib import Path

import pytest

from core.params import SlamParams, SpikeParams, load_params, params_to_toml


def test_nan_and_out_of_range_name_the_field() -> None:
    with pytest.raises(ValueError, match="spikes.slope_diff_rad"):
        SpikeParams(slope_diff_rad=math.nan)
    with pytest.raises(ValueError, match=r"association.k: 5.0 is outside"):
        SlamParams().with_value("association.k", 5.0)
    with pytest.raises(ValueError, match="association.gate"):
        SlamParams().with_value("association.gate", "psychic")
    with pytest.raises(ValueError, match="spikes.nope: unknown parameter"):
        SlamParams().with_override("spikes.nope=1")


def test_override_and_toml_round_trip(tmp_path: Path) -> None:
    params = SlamParams().with_override("spikes.slope_diff_rad=0.7").with_override("depth.slice_row=200")
    assert params.spikes.slope_diff_rad == 0.7 and params.depth.slice_row == 200
    path = tmp_path / "p.toml"
    path.write_text(params_to_toml(params))
    assert load_params(path) == params


def test_bad_toml_is_an_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[spikes]\nslope_diff_rad = \n")
    with pytest.raises(ValueError, match="bad.toml"):
        load_params(path)


def test_shipped_defaults_file_matches_the_code() -> None:
    path = Path(__file__).resolve().parents[2] / "resources" / "defaults.toml"
    assert load_params(path) == SlamParams()
