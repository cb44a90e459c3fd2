"""`--scan kinect|laser|merged` on `slamdesk sim`, `replay` and `log` (issue 12)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main
from drivers.session import open_session, topics

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def merged_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("merged")
    argv = ["sim", "--scan", "merged", "--seconds", "2", "--backend", "hector", "--direct", "--quiet",
            "--out", str(root / "out"), "--record", str(root / "s.mcap")]
    assert main(argv) == 0
    return root


def test_sim_scan_merged_writes_the_outputs_and_records_the_laser(merged_run: Path) -> None:
    out = merged_run / "out"
    for name in ("metrics.json", "trajectory_est.tum", "trajectory_odom.tum", "trajectory_truth.tum",
                 "map.pgm", "map.yaml", "landmarks.csv"):
        assert (out / name).is_file(), name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["frames"] == 60 and metrics["scan"] == "merged"
    with open_session(merged_run / "s.mcap") as session:
        counts = {t.name: t.count for t in session.topics()}
        assert counts[topics.SCAN.name] == 20  # 10 Hz for 2 s
        laser = [f.laser for f in session.frames()]
    assert [s is not None for s in laser[:6]] == [True, False, False] * 2
    assert session.params.frontend.scan == "merged"


def test_replay_reads_the_recorded_scans(merged_run: Path, tmp_path: Path) -> None:
    assert main(["replay", str(merged_run / "s.mcap"), "--scan", "laser", "--out", str(tmp_path), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["frames"] == 60 and (tmp_path / "map.pgm").is_file()


def test_replay_asking_for_the_laser_of_a_session_without_one_is_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    session = tmp_path / "plain.mcap"
    assert main(["sim", "--seconds", "0.5", "--direct", "--quiet", "--out", str(tmp_path / "sim"),
                 "--record", str(session)]) == 0
    capsys.readouterr()
    assert main(["replay", str(session), "--scan", "laser", "--out", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scan laser needs laser scans on /scan" in err[0]


def test_log_scan_kinect_crops_and_merged_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = DATA / "intel_excerpt.clf"
    assert main(["log", str(log), "--scan", "kinect", "--max-steps", "20", "--out", str(tmp_path), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["fov_deg"] == 57.0 and metrics["range_m"] == [0.8, 4.0]
    capsys.readouterr()
    assert main(["log", str(log), "--scan", "merged", "--out", str(tmp_path / "m"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no Kinect" in err[0]
