"""The command line: real runs write their outputs; bad input is one line and a non-zero exit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main


def test_short_sim_writes_every_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["sim", "--world", "lab", "--drive", "square", "--seconds", "4", "--seed", "3", "--out", str(out)]) == 0
    for name in ("metrics.json", "trajectory_est.tum", "trajectory_odom.tum", "trajectory_truth.tum", "landmarks.csv"):
        assert (out / name).is_file(), name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["frames"] == 120
    assert set(metrics["ate_rmse_m"]) == {"odom", "slam"}
    assert metrics["landmarks"] >= 1
    lines = (out / "trajectory_est.tum").read_text().splitlines()
    assert len(lines) == 120 and len(lines[0].split()) == 8
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["frames"] == 120


def test_same_seed_same_result(tmp_path: Path) -> None:
    for name in ("a", "b"):
        argv = ["sim", "--drive", "square", "--seconds", "2", "--seed", "5", "--quiet", "--out", str(tmp_path / name)]
        assert main(argv) == 0
    assert (tmp_path / "a" / "trajectory_est.tum").read_text() == (tmp_path / "b" / "trajectory_est.tum").read_text()


@pytest.mark.parametrize(("argv", "message"), [
    (["sim", "--world", "atlantis"], "unknown world 'atlantis'"),
    (["sim", "--drive", "moonwalk"], "unknown drive script 'moonwalk'"),
    (["sim", "--param", "spikes.slope_diff_rad=nan"], "spikes.slope_diff_rad: nan is not a finite number"),
    (["sim", "--param", "association.cap_m=99"], "association.cap_m: 99 is outside"),
    (["sim", "--seconds", "-3"], "--seconds"),
    (["sim", "--backend", "magic"], "unknown backend 'magic'"),
    (["teleport"], "unknown command 'teleport'"),
])
def test_bad_input_is_one_line_and_exit_2(argv: list[str], message: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*argv, *(["--out", str(tmp_path)] if argv[0] == "sim" else [])]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err
    assert len(err.splitlines()) == 1


def test_bad_drive_file_names_the_step(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = tmp_path / "bad.toml"
    script.write_text("steps = [{ forward_m = 1.0 }, { fly_m = 2 }]\n")
    assert main(["sim", "--drive", str(script), "--out", str(tmp_path)]) == 2
    assert "bad.toml: steps[1]: unknown step 'fly_m'" in capsys.readouterr().err


def test_sim_record_then_replay_gives_the_same_figures(tmp_path: Path) -> None:
    session = tmp_path / "s.mcap"
    live, replay = tmp_path / "live", tmp_path / "replay"
    assert main(["sim", "--drive", "loop", "--seconds", "3", "--seed", "3", "--quiet", "--record", str(session),
                 "--out", str(live)]) == 0
    assert main(["replay", str(session), "--out", str(replay)]) == 0
    a = json.loads((live / "metrics.json").read_text())
    b = json.loads((replay / "metrics.json").read_text())
    assert a["frames"] == b["frames"] == 90
    assert a["ate_rmse_m"]["slam"] == pytest.approx(b["ate_rmse_m"]["slam"], abs=1e-9)
    assert (live / "trajectory_est.tum").read_text() == (replay / "trajectory_est.tum").read_text()
    assert main(["sim", "--seconds", "1", "--record", str(session), "--out", str(live)]) == 2  # never overwrite
