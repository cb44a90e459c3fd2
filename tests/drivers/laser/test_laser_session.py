"""Laser scans in a session: sensor_msgs/LaserScan on /scan, written by the recorder, read back by rosbags."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from core.params import SlamParams
from core.records import DepthFrame, Intrinsics, OdomDelta, Pose2D, Scan, frozen_array
from drivers.session import SessionRecorder, messages, open_session, topics
from drivers.sim.laser import SimLaserModel, render_scan
from drivers.sim.world import load_world

TINY = Intrinsics(32, 24, 30.0, 30.0, 15.5, 11.5)


def laser_scans(count: int) -> list[Scan]:
    world, model, rng = load_world("lab"), SimLaserModel(dropout=0.05), np.random.default_rng(7)
    scans = []
    for i in range(count):
        scan = render_scan(world, world.start, 0.1 * i, model, rng)
        ranges = np.array(scan.ranges_m)
        ranges[:3] = [np.inf, -np.inf, np.nan]  # every REP 117 value, whatever the world gives
        scans.append(Scan(0.05 + 0.1 * i, scan.angles_rad, frozen_array(ranges), scan.range_min_m, scan.range_max_m))
    return scans


def record(path: Path, scans: list[Scan]) -> None:
    with SessionRecorder(path, source="synthetic", app_version="test", params=SlamParams(), intrinsics=TINY) as rec:
        for i, scan in enumerate(scans):
            stamp = 0.1 * i
            raw = np.full((24, 32), 1000 << 3, dtype=np.uint16)
            rec.record_frame(DepthFrame.from_sdk(stamp, raw), OdomDelta(stamp, 0.01, 0.0, 0.0), Pose2D(0, 0, 0), None)
            rec.record_scan(scan)


def test_scans_round_trip_through_the_session_file_with_rep117_values(tmp_path: Path) -> None:
    path = tmp_path / "laser.mcap"
    scans = laser_scans(5)
    record(path, scans)
    humble = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([path], default_typestore=humble) as reader:
        conns = [c for c in reader.connections if c.topic == topics.SCAN.name]
        assert [(c.msgtype, c.msgcount) for c in conns] == [("sensor_msgs/msg/LaserScan", 5)]
        read = [(stamp_ns, raw) for _, stamp_ns, raw in reader.messages(conns)]
    for scan, (stamp_ns, raw) in zip(scans, read, strict=True):
        assert stamp_ns == messages.stamp_ns(scan.stamp_s)
        msg = humble.deserialize_cdr(raw, "sensor_msgs/msg/LaserScan")  # the standard type
        assert msg.header.frame_id == "laser" and len(msg.ranges) == 769
        assert msg.angle_increment == pytest.approx(2.0 * math.pi / 1024)
        back = messages.scan_of(raw)
        assert back.stamp_s == pytest.approx(scan.stamp_s, abs=1e-9)
        np.testing.assert_allclose(back.angles_rad, scan.angles_rad, atol=1e-6)
        np.testing.assert_array_equal(back.ranges_m, scan.ranges_m.astype(np.float32).astype(np.float64))
        assert back.ranges_m[0] == np.inf and back.ranges_m[1] == -np.inf and np.isnan(back.ranges_m[2])
        assert (back.range_min_m, back.range_max_m) == pytest.approx((0.02, 5.6))
    with open_session(path) as session:  # the rest of the session reads as before
        assert len(list(session.frames())) == 5
        assert {t.name: t.count for t in session.topics()}[topics.SCAN.name] == 5


def test_unevenly_spaced_beams_are_refused_before_they_reach_the_writer(tmp_path: Path) -> None:
    uneven = Scan(0.0, frozen_array(np.array([0.0, 0.1, 0.3])), frozen_array(np.ones(3)), 0.1, 5.0)
    with SessionRecorder(tmp_path / "s.mcap", source="synthetic", app_version="test", params=SlamParams(),
                         intrinsics=TINY) as rec, pytest.raises(ValueError, match="evenly spaced"):
        rec.record_scan(uneven)
