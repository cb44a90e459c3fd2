"""The simulated CARMEN log: it reads back as the benchmark logs do, and its relations score the truth as zero."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from core.records import OdomDelta, Pose2D, Scan
from core.relations import relation_errors
from drivers.logs.carmen import CarmenReader
from drivers.logs.relations import read_relations, read_tum
from drivers.sim.carmen_log import NO_RETURN_M, keyframes, simulate, truth_relations, write_log
from drivers.sim.drive_script import compile_drive
from drivers.sim.world import load_world

# east down the south corridor, about turn, half way back (the corridor is 2.2 m wide: no turn into a wall)
SHORT = {"speed_mps": 0.4, "steps": [{"forward_m": 3.0}, {"turn_deg": 180}, {"forward_m": 1.5}]}


def _short_log(tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    path = tmp_path / "office.clf"
    written = write_log(path, simulate(load_world("office"), compile_drive(SHORT), seed=3))
    return path, written.scan_stamps_s, written.truth


def test_the_log_reads_back_with_every_scan_and_the_odometry_at_it(tmp_path: Path) -> None:
    path, stamps, truth = _short_log(tmp_path)
    with CarmenReader(path) as reader:
        records = list(reader.messages())
    scans = [r for r in records if isinstance(r, Scan)]
    assert len(scans) == len(stamps) == len(truth)
    assert [s.stamp_s for s in scans] == pytest.approx(list(stamps), abs=1e-6)
    angles = np.asarray(scans[0].angles_rad)
    assert angles.size == 180 and angles[0] == pytest.approx(-math.pi / 2) and angles[1] - angles[0] == pytest.approx(
        math.radians(1.0))
    # the first scan is taken at the start pose, facing east down the south corridor: the wall 1.1 m to the right
    assert float(np.asarray(scans[0].ranges_m)[0]) == pytest.approx(1.1, abs=0.05)
    # the wheel odometry runs: the summed deltas reach about the driven 4.5 m (the encoders err by ~1 %)
    odom = [r for r in records if isinstance(r, OdomDelta)]
    travelled = sum(math.hypot(d.dx_m, d.dy_m) for d in odom)
    assert 4.3 < travelled < 4.7


def test_no_return_is_written_as_the_sick_does_and_read_as_inf(tmp_path: Path) -> None:
    path, _, _ = _short_log(tmp_path)
    first = next(line for line in path.read_text().splitlines() if line.startswith("FLASER"))
    values = [float(v) for v in first.split()[2:182]]
    assert max(values) <= NO_RETURN_M
    with CarmenReader(path) as reader:
        scan = next(r for r in reader.messages() if isinstance(r, Scan))
    r = np.asarray(scan.ranges_m)
    assert np.all(np.isfinite(r) | np.isposinf(r))
    assert np.isposinf(r[np.asarray(values) >= NO_RETURN_M]).all()


def test_relations_score_the_true_path_zero_and_a_bent_one_not(tmp_path: Path) -> None:
    _, stamps, truth = _short_log(tmp_path)
    relations = truth_relations(stamps, truth)
    assert len(relations) >= 2 * (len(keyframes(truth)) - 2)
    exact = relation_errors(stamps, truth, relations)
    assert float(exact.translation_m.max()) < 1e-9 and float(exact.rotation_rad.max()) < 1e-9
    bent = truth.copy()
    half = len(bent) // 2
    origin = bent[half, :2].copy()
    c, s = math.cos(0.05), math.sin(0.05)  # a 0.05 rad kink half way
    d = bent[half:, :2] - origin
    bent[half:, :2] = origin + d @ np.array([[c, s], [-s, c]])
    bent[half:, 2] += 0.05
    errors = relation_errors(stamps, bent, relations)
    assert float(errors.rotation_rad.max()) == pytest.approx(0.05, abs=1e-6)


def test_revisits_become_long_relations() -> None:
    stamps = np.arange(200, dtype=float)
    # out 10 m along x and back along the same line: the way back passes every keyframe of the way out
    x = np.concatenate([np.linspace(0, 10, 100), np.linspace(10, 0, 100)])
    yaw = np.concatenate([np.zeros(100), np.full(100, math.pi)])
    truth = np.column_stack([x, np.zeros(200), yaw])
    relations = truth_relations(stamps, truth, revisit_after_s=50.0, revisit_within_rad=math.pi)
    long = [r for r in relations if r.t2_s - r.t1_s > 50.0]
    assert long and all(abs(abs(r.dyaw_rad) - math.pi) < 1e-9 for r in long)


def test_sim_log_command_writes_a_log_that_slamdesk_log_and_relations_score(tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    drive = tmp_path / "short.toml"
    drive.write_text('speed_mps = 0.4\nsteps = [{ forward_m = 3.0 }, { turn_deg = 180 }, { forward_m = 1.5 }]\n')
    out = tmp_path / "sim"
    assert main(["sim-log", "--world", "office", "--drive", str(drive), "--seed", "2", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["scans"] > 100 and (out / "truth.tum").is_file()
    run = tmp_path / "run"
    assert main(["log", str(out / "office.clf"), "--backend", "hector", "--quiet", "--out", str(run)]) == 0
    capsys.readouterr()
    assert main(["relations", str(run / "trajectory_est.tum"), str(out / "office.relations")]) == 0
    scored = json.loads(capsys.readouterr().out)
    assert scored["relations"] == len(read_relations(out / "office.relations")[0])
    assert scored["trans_mean_m"] < 0.05 and scored["rot_mean_deg"] < 1.0
    # the dead reckoning, scored the same way, is far worse: the Create's encoders overstate turns by 25 %
    odom = tmp_path / "odom.tum"
    odom.write_text((run / "trajectory_odom.tum").read_text())
    assert main(["relations", str(odom), str(out / "office.relations")]) == 0
    assert json.loads(capsys.readouterr().out)["rot_mean_deg"] > 2 * scored["rot_mean_deg"]
    stamps, _ = read_tum(out / "truth.tum")
    assert len(stamps) == summary["scans"]


def test_truth_is_in_the_world_frame_from_the_start_pose(tmp_path: Path) -> None:
    _, _, truth = _short_log(tmp_path)
    start = load_world("office").start
    assert Pose2D(*truth[0]) == Pose2D(start.x_m, start.y_m, start.yaw_rad)
    assert truth[-1, 0] == pytest.approx(start.x_m + 1.5, abs=0.05)
    assert truth[-1, 1] == pytest.approx(start.y_m, abs=0.05)
