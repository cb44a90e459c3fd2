"""CARMEN reader: the Radish intel excerpt in tests/data, and write-then-read of malformed and ROBOTLASER1 lines."""

from __future__ import annotations

import bz2
import math
from pathlib import Path

import numpy as np
import pytest

from core.records import OdomDelta, Pose2D, Scan
from drivers.logs.carmen import CarmenReader, beam_angles
from drivers.logs.records import LaserMount
from drivers.logs.text import LogFormatError

EXCERPT = Path(__file__).resolve().parents[2] / "data" / "intel_excerpt.clf"


def read(path: Path, lenient: bool = False) -> list[object]:
    with CarmenReader(path, lenient) as reader:
        return list(reader.messages())


def test_excerpt_scans_carry_the_ipc_timestamp_and_180_beams() -> None:
    records = read(EXCERPT)
    scans = [r for r in records if isinstance(r, Scan)]
    assert len(scans) == 131
    first = scans[0]
    assert first.stamp_s == pytest.approx(976052857.337530)
    assert first.ranges_m.size == 180
    assert first.angles_rad[0] == pytest.approx(-math.pi / 2)
    assert first.angles_rad[1] - first.angles_rad[0] == pytest.approx(math.radians(1.0))
    assert not first.ranges_m.flags.writeable


def test_dead_reckoning_at_each_scan_is_the_logs_odometry_pose() -> None:
    # The FLASER odom fields of the last scan in the excerpt, relative to the first pose of the log.
    lines = [ln.split() for ln in EXCERPT.read_text().splitlines() if ln.startswith(("ODOM", "FLASER"))]
    first = lines[0]
    start = Pose2D(*map(float, first[1:4])) if first[0] == "ODOM" else None
    last_flaser = [ln for ln in lines if ln[0] == "FLASER"][-1]
    n = int(last_flaser[1])
    last = Pose2D(*map(float, last_flaser[2 + n + 3: 2 + n + 6]))
    pose = Pose2D(0.0, 0.0, 0.0)
    for record in read(EXCERPT):
        if isinstance(record, OdomDelta):
            pose = pose.compose(record.as_pose())
    assert start is not None
    expected = last.relative_to(start)
    assert (pose.x_m, pose.y_m, pose.yaw_rad) == pytest.approx((expected.x_m, expected.y_m, expected.yaw_rad),
                                                               abs=1e-9)


def test_no_return_is_inf_and_zero_is_nan(tmp_path: Path) -> None:
    path = tmp_path / "a.clf"
    ranges = " ".join(["1.5"] * 178 + ["81.83", "0.0"])
    path.write_text(f"PARAM robot_frontlaser_offset 0.1 nohost 0\nFLASER 180 {ranges} 0 0 0 1 2 0.5 10.25 h 0.1\n")
    records = read(path)
    assert isinstance(records[0], LaserMount) and records[0].pose.x_m == pytest.approx(0.1)
    scan = records[-1]
    assert isinstance(scan, Scan) and scan.stamp_s == 10.25
    assert np.isposinf(scan.ranges_m[178]) and np.isnan(scan.ranges_m[179])


def test_bz2_reads_like_plain(tmp_path: Path) -> None:
    path = tmp_path / "excerpt.clf.bz2"
    path.write_bytes(bz2.compress(EXCERPT.read_bytes()))
    assert len([r for r in read(path) if isinstance(r, Scan)]) == 131


def test_malformed_line_names_file_and_line_or_is_counted_when_lenient(tmp_path: Path) -> None:
    good = EXCERPT.read_text().splitlines()[:40]
    bad = good + ["FLASER 180 1.0 2.0 oops", "ODOM 1 2 x 0 0 0 5.0 h 0"] + good[30:40]
    path = tmp_path / "bad.clf"
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(LogFormatError, match=r"bad\.clf:41: FLASER"):
        read(path)
    with CarmenReader(path, lenient=True) as reader:
        records = list(reader.messages())
        assert reader.skipped == 2
    assert any(isinstance(r, Scan) for r in records)


def test_robotlaser1_mount_and_angles_from_the_message(tmp_path: Path) -> None:
    n = 5
    ranges = " ".join(["2.0"] * n)
    # laser pose 0.2 m ahead of the robot pose, robot at (1, 1) facing +y
    line = (f"ROBOTLASER1 0 -0.5 1.0 0.25 8.0 0.01 0 {n} {ranges} 0 1.0 1.2 1.5708 1.0 1.0 1.5708 "
            "0 0 0 0 0 42.0 host 0.0")
    path = tmp_path / "r.clf"
    path.write_text(line + "\n")
    records = read(path)
    mount = next(r for r in records if isinstance(r, LaserMount))
    assert mount.pose.x_m == pytest.approx(0.2, abs=1e-3) and mount.pose.y_m == pytest.approx(0.0, abs=1e-3)
    scan = next(r for r in records if isinstance(r, Scan))
    assert scan.angles_rad == pytest.approx([-0.5, -0.25, 0.0, 0.25, 0.5])
    assert scan.stamp_s == 42.0


def test_flaser_beam_steps_follow_gmapping() -> None:
    assert beam_angles(181)[-1] == pytest.approx(math.pi / 2)
    assert beam_angles(360)[1] - beam_angles(360)[0] == pytest.approx(math.radians(0.5))
