"""Write-then-read: a session gives back bit for bit what was recorded, and other tools can open it."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from core.params import SlamParams
from core.records import Landmark, Pose2D
from drivers.session import SessionRecorder, messages, open_session, topics
from drivers.sim.kinect import KinectModel


def test_frames_round_trip_exactly(sim_session: Any) -> None:
    with open_session(sim_session.path) as session:
        frames = list(session.frames())
        assert session.complete and session.damage is None
        assert session.intrinsics == KinectModel().intrinsics
    assert len(frames) == len(sim_session.ticks) == 60
    integrated = Pose2D(0.0, 0.0, 0.0)
    for tick, item in zip(sim_session.ticks, frames, strict=True):
        assert item.odom == tick.odom  # float64 fields and stamp compared bit for bit
        assert item.frame.stamp_s == tick.frame.stamp_s
        np.testing.assert_array_equal(item.frame.depth_mm, tick.frame.depth_mm)
        np.testing.assert_array_equal(item.frame.player_index, tick.frame.player_index)
        assert item.truth is not None
        assert (item.truth.x_m, item.truth.y_m) == (tick.truth.pose.x_m, tick.truth.pose.y_m)
        assert item.truth.yaw_rad == pytest.approx(tick.truth.pose.yaw_rad, abs=1e-12)
        integrated = integrated.compose(tick.odom.as_pose())
        assert item.integrated is not None and item.integrated.x_m == pytest.approx(integrated.x_m, abs=1e-12)


def test_header_params_and_side_channels(tmp_path: Path, make_tiny_frames: Any, tiny_intrinsics: Any) -> None:
    path = tmp_path / "s.mcap"
    params = SlamParams().with_value("spikes.slope_diff_rad", 1.3)
    changed = params.with_value("spikes.slope_diff_rad", 1.6)
    with SessionRecorder(path, source="synthetic", app_version="9.9", params=params, intrinsics=tiny_intrinsics,
                         metadata={"world": "lab"}) as recorder:
        for index, (frame, odom, truth) in enumerate(make_tiny_frames(10)):
            if index == 5:
                recorder.record_params(frame.stamp_s, changed)
                recorder.record_event(frame.stamp_s, "bump", "left bumper")
            recorder.record_cmd_vel(frame.stamp_s, 0.25, -0.5)
            recorder.record_frame(frame, odom, None, truth)
            recorder.record_slam(frame.stamp_s, Pose2D(1.0, 2.0, 0.3), np.eye(3) * 0.01,
                                 [Landmark(7, 1.0, 2.0, 0.01, 0.001, 0.02, 4)])
    with open_session(path) as session:
        assert (session.source, session.app_version, session.metadata) == ("synthetic", "9.9", {"world": "lab"})
        assert session.params == params and session.intrinsics == tiny_intrinsics
        changes = session.param_changes()
        assert [c.params for c in changes] == [params, changed]
        assert changes[1].stamp_s == make_tiny_frames(10)[5][0].stamp_s
        assert [(e.kind, e.text) for e in session.events()] == [("bump", "left bumper")]
        read = list(session.frames())
        assert [f.params for f in read] == [None] * 5 + [changed] + [None] * 4
        assert session.params_at(0.0) == params and session.params_at(0.2) == changed
        assert [c[1:] for c in session.cmd_vel()] == [(0.25, -0.5)] * 10
        counts = {t.name: t.count for t in session.topics()}
        assert counts[topics.SLAM_LANDMARKS.name] == counts[topics.SLAM_POSE.name] == 10
        assert session.duration_s == pytest.approx(9 / 30.0, abs=1e-6)


def test_opens_in_rosbags_with_the_standard_type_store(sim_session: Any) -> None:
    humble = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([sim_session.path], default_typestore=humble) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts[topics.DEPTH.name] == 60 and counts[topics.ODOM_DELTA.name] == 60
        assert {c.topic: c.msgtype for c in reader.connections}[topics.CMD_VEL.name] == "geometry_msgs/msg/Twist"
        depth = [c for c in reader.connections if c.topic == topics.DEPTH.name]
        _, stamp_ns, raw = next(reader.messages(depth))
        image = humble.deserialize_cdr(raw, "sensor_msgs/msg/Image")  # the standard type, not the embedded one
        assert (image.encoding, image.width, image.height, image.step) == ("16UC1", 640, 480, 1280)
        sdk = np.frombuffer(image.data, dtype="<u2").reshape(480, 640)
        first = sim_session.ticks[0].frame
        np.testing.assert_array_equal(sdk >> 3, first.depth_mm)
        np.testing.assert_array_equal(sdk & 7, first.player_index)
        delta = [c for c in reader.connections if c.topic == topics.ODOM_DELTA.name]
        _, _, raw = next(reader.messages(delta))
        twist = humble.deserialize_cdr(raw, "geometry_msgs/msg/TwistStamped").twist
        odom = sim_session.ticks[0].odom
        assert (twist.linear.x, twist.linear.y, twist.angular.z) == (odom.dx_m, odom.dy_m, odom.dyaw_rad)
        assert stamp_ns == round(first.stamp_s * 1e9)


def test_seek_starts_at_the_first_frame_at_or_after_the_time(sim_session: Any) -> None:
    with open_session(sim_session.path) as session:
        later = list(session.frames(start_s=1.0))
        start = session.start_stamp_s
    expected = [t for t in sim_session.ticks if t.frame.stamp_s >= start + 1.0]
    assert [f.frame.stamp_s for f in later] == [t.frame.stamp_s for t in expected]
    assert later[0].odom == expected[0].odom


def test_a_slow_writer_drops_images_counts_them_and_keeps_their_odometry(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, make_tiny_frames: Any, tiny_intrinsics: Any) -> None:
    gate = threading.Event()
    encode = messages.depth_image

    def held(frame, ns):  # type: ignore[no-untyped-def]
        gate.wait(timeout=30)
        return encode(frame, ns)

    monkeypatch.setattr(messages, "depth_image", held)
    frames = make_tiny_frames(8)
    path = tmp_path / "drops.mcap"
    with SessionRecorder(path, source="synthetic", app_version="test", params=SlamParams(), intrinsics=tiny_intrinsics,
                         queue_frames=2) as recorder:
        for frame, odom, truth in frames[:6]:
            recorder.record_frame(frame, odom, None, truth)
        assert recorder.dropped_frames == 4  # two images wait (one held in the writer), four are dropped
        gate.set()
        _wait_until(lambda: recorder.queued_frames == 0)
        frame, odom, truth = frames[6]
        recorder.record_frame(frame, odom, None, truth)
    with open_session(path) as session:
        read = list(session.frames())
        counts = {t.name: t.count for t in session.topics()}
    assert [f.seq for f in read] == [0, 1, 6]
    assert counts[topics.FRAME.name] == 7 and counts[topics.DEPTH.name] == 3
    assert read[2].dropped_before == 4
    motion = frames[2][1]
    for _, odom, _ in frames[3:7]:
        motion = motion.combined(odom)
    assert read[2].odom == motion  # the dropped frames' motion is folded into the next frame


def test_bad_records_are_refused_in_the_callers_thread(tmp_path: Path, make_tiny_frames: Any,
                                                      tiny_intrinsics: Any) -> None:
    frame, odom, truth = make_tiny_frames(1)[0]
    with SessionRecorder(tmp_path / "s.mcap", source="x", app_version="t", params=SlamParams(),
                         intrinsics=tiny_intrinsics) as recorder:
        with pytest.raises(ValueError, match="not a finite time"):
            recorder.record_cmd_vel(float("nan"), 0.0, 0.0)
        wrong = type(frame)(frame.stamp_s, np.zeros((10, 10), np.uint16), None)
        with pytest.raises(ValueError, match="depth frame is 10x10"):
            recorder.record_frame(wrong, odom, None, truth)
        recorder.record_frame(frame, odom, None, truth)
    with pytest.raises(FileExistsError):
        SessionRecorder(tmp_path / "s.mcap", source="x", app_version="t", params=SlamParams(),
                        intrinsics=tiny_intrinsics)


def _wait_until(condition, timeout_s: float = 30.0) -> None:  # type: ignore[no-untyped-def]
    import time

    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


def test_a_camera_without_player_index_reads_back_without_one(tmp_path: Path, make_tiny_frames: Any,
                                                              tiny_intrinsics: Any) -> None:
    frames = [(type(f)(f.stamp_s, f.depth_mm, None), o, t) for f, o, t in make_tiny_frames(3)]
    path = tmp_path / "plain.mcap"
    with SessionRecorder(path, source="freenect", app_version="t", params=SlamParams(),
                         intrinsics=tiny_intrinsics) as recorder:
        for frame, odom, _ in frames:
            recorder.record_frame(frame, odom)
    with open_session(path) as session:
        read = list(session.frames())
        assert not session.has_player_index
    assert all(item.frame.player_index is None and item.truth is None for item in read)
    np.testing.assert_array_equal(read[1].frame.depth_mm, frames[1][0].depth_mm)


def test_the_simulator_recording_has_a_player_index(sim_session: Any) -> None:
    with open_session(sim_session.path) as session:
        assert session.has_player_index
