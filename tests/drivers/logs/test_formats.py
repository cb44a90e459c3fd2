"""Mines, DP-SLAM, MRCLAM, Victoria Park and g2o readers: write-then-read round trips on tmp_path."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from core.records import OdomDelta, Pose2D, Scan
from drivers.logs.detect import detect_format, open_log
from drivers.logs.dpslam import DpSlamReader
from drivers.logs.g2o import G2oReader
from drivers.logs.mines import MinesReader
from drivers.logs.mrclam import MrclamReader
from drivers.logs.records import GraphEdge, GraphVertex, LandmarkSighting
from drivers.logs.text import LogFormatError


def mines_line(stamp_us: int, left: int, right: int, range_mm: int = 1500) -> str:
    tokens = [str(stamp_us), "0", str(left), str(right)] + ["0"] * 20 + [str(range_mm)] * 682 + ["0"]
    tokens[24] = "7"  # an URG error code
    return " ".join(tokens) + " \n"


def test_mines_ticks_become_arcs_and_error_codes_nan(tmp_path: Path) -> None:
    path = tmp_path / "exp.dat"
    turn = 2000  # one wheel turn
    path.write_text(mines_line(1_000_000, 0, 0) + mines_line(1_100_000, turn, turn))
    with MinesReader(path) as reader:
        records = list(reader.messages())
    odom = next(r for r in records if isinstance(r, OdomDelta))
    assert odom.dx_m == pytest.approx(2 * math.pi * 0.077) and odom.dyaw_rad == pytest.approx(0.0)
    scan = [r for r in records if isinstance(r, Scan)][-1]
    assert scan.stamp_s == pytest.approx(1.1)
    assert np.isnan(scan.ranges_m[0]) and scan.ranges_m[1] == pytest.approx(1.5)
    assert scan.angles_rad[0] == pytest.approx(-math.radians(120)) and scan.angles_rad[-1] > 0
    assert detect_format(path) == "mines"


def test_mines_truncated_line_is_an_error_unless_lenient(tmp_path: Path) -> None:
    path = tmp_path / "cut.dat"
    path.write_text(mines_line(1, 0, 0) + " ".join(mines_line(2, 1, 1).split()[:600]) + "\n")
    with pytest.raises(LogFormatError, match=r"cut\.dat:2: expected"):
        list(MinesReader(path).messages())
    reader = MinesReader(path, lenient=True)
    assert sum(isinstance(r, Scan) for r in reader.messages()) == 1 and reader.skipped == 1


def test_dpslam_pairs_and_no_return(tmp_path: Path) -> None:
    path = tmp_path / "loop.log"
    laser = "Laser 181 " + " ".join(["2.0"] * 180 + ["8.183"])
    path.write_text(f"Odometry 1 2 0\n{laser}\nOdometry 2 2 0.1\n{laser}\n")
    records = list(DpSlamReader(path).messages())
    odom = next(r for r in records if isinstance(r, OdomDelta))
    assert odom.dx_m == pytest.approx(1.0) and odom.dyaw_rad == pytest.approx(0.1)
    scans = [r for r in records if isinstance(r, Scan)]
    assert [s.stamp_s for s in scans] == [0.0, 1.0]
    assert np.isposinf(scans[0].ranges_m[-1])
    assert detect_format(path) == "dpslam"
    path.write_text("Odometry 1 2\n")
    with pytest.raises(LogFormatError, match=":1: Odometry"):
        list(DpSlamReader(path).messages())


def write_mrclam(folder: Path) -> None:
    folder.mkdir()
    (folder / "Barcodes.dat").write_text("# header\n1 5\n6 72\n7 27\n")
    (folder / "Landmark_Groundtruth.dat").write_text("6 1.0 0.0 0.001 0.001\n7 0.0 1.0 0.001 0.001\n")
    (folder / "Robot2_Odometry.dat").write_text("10.0 0.5 0.0\n11.0 0.0 1.0\n12.0 0.0 0.0\n")
    (folder / "Robot2_Measurement.dat").write_text("10.5 72 2.0 0.1\n10.5 5 1.0 0.0\n11.5 27 3.0 -0.2\n11.5 99 1 1\n")


def test_mrclam_splits_odometry_at_sightings_and_maps_barcodes(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    write_mrclam(folder)
    reader = MrclamReader(folder, robot=2)
    records = list(reader.messages())
    sightings = [r for r in records if isinstance(r, LandmarkSighting)]
    assert [(s.landmark_id, s.stamp_s) for s in sightings] == [(6, 10.5), (7, 11.5)]
    assert reader.ignored == {"robot": 1, "unknown_barcode": 1}
    pose = Pose2D(0.0, 0.0, 0.0)
    for r in records:
        if isinstance(r, OdomDelta):
            pose = pose.compose(r.as_pose())
        if isinstance(r, LandmarkSighting) and r.landmark_id == 6:
            assert pose.x_m == pytest.approx(0.25)  # 0.5 m/s for 0.5 s
    assert pose.yaw_rad == pytest.approx(1.0)
    assert [t.landmark_id for t in reader.truth] == [6, 7]
    assert detect_format(folder) == "mrclam"
    with pytest.raises(FileNotFoundError, match="Robot3"):
        MrclamReader(folder, robot=3)


def test_g2o_vertices_and_symmetric_information(tmp_path: Path) -> None:
    path = tmp_path / "g.g2o"
    path.write_text("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0.5\nEDGE_SE2 0 1 1 0 0.5 10 1 2 20 3 30\nFIX 0\n")
    reader = G2oReader(path)
    records = list(reader.messages())
    assert isinstance(records[1], GraphVertex) and records[1].pose.yaw_rad == 0.5
    edge = records[2]
    assert isinstance(edge, GraphEdge) and (edge.from_id, edge.to_id) == (0, 1)
    assert np.array_equal(edge.information, edge.information.T) and edge.information[1, 2] == 3
    assert reader.ignored == {"FIX": 1}
    path.write_text("EDGE_SE2 0 1 1 0\n")
    with pytest.raises(LogFormatError, match=":1: EDGE_SE2"):
        list(G2oReader(path).messages())


def test_victoria_park_trees_in_the_robot_frame(tmp_path: Path) -> None:
    folder = tmp_path / "ufastslam_preextracted"
    folder.mkdir()
    for name, text in {"time.txt": "0\n1000\n", "speed.txt": "1.0\n1.0\n", "steering.txt": "0\n0\n",
                       "lasersampling.txt": "500\n", "ObservationDistance.txt": "10.0 0.0\n",
                       "ObservationAngle.txt": f"{math.pi / 2} 2.7e-8\n"}.items():
        (folder / name).write_text(text)
    records = list(open_log(tmp_path).messages())
    sightings = [r for r in records if isinstance(r, LandmarkSighting)]
    assert len(sightings) == 1  # the zero-distance padding is no tree
    s = sightings[0]
    # straight ahead of the laser, which is 3.78 m ahead and 0.5 m left of the rear axle
    assert s.range_m == pytest.approx(math.hypot(13.78, 0.5)) and s.bearing_rad == pytest.approx(math.atan2(0.5, 13.78))


def test_unknown_file_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "x.txt"
    path.write_text("hello world\n")
    with pytest.raises(ValueError, match="unknown log format"):
        detect_format(path)
    with pytest.raises(FileNotFoundError):
        open_log(tmp_path / "missing.clf")
