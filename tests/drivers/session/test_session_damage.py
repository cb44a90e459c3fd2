"""Bad input: truncated and overwritten files, bags that are not sessions, files that are not bags."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from drivers.session import NotASessionError, SessionDamagedError, SessionError, open_session
from drivers.session.mcap_reader import McapReader


def chunk_offsets(path: Path) -> list[int]:
    reader = McapReader(path)
    try:
        return [c.offset for c in reader.chunks]
    finally:
        reader.close()


def read_all(path: Path) -> tuple[list[Any], Any]:
    with open_session(path) as session:
        return list(session.frames()), session


def test_the_tiny_session_is_whole(tiny_session: Any) -> None:
    path, recorded = tiny_session
    frames, session = read_all(path)
    assert session.complete and len(frames) == len(recorded) and len(chunk_offsets(path)) >= 10


def test_a_truncated_file_replays_up_to_the_damage(tiny_session: Any) -> None:
    path, recorded = tiny_session
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.6)])
    with open_session(path) as session:
        assert not session.complete
        assert session.damage is not None and "ends inside" in session.damage
        frames = list(session.frames())
    assert 5 < len(frames) < len(recorded)
    for item, (frame, odom, _) in zip(frames, recorded, strict=False):
        assert item.odom == odom and item.frame.stamp_s == frame.stamp_s
        np.testing.assert_array_equal(item.frame.depth_mm, frame.depth_mm)


def test_a_file_cut_at_a_chunk_boundary_is_unfinished_but_undamaged(tiny_session: Any) -> None:
    path, recorded = tiny_session
    cut = chunk_offsets(path)[8]
    path.write_bytes(path.read_bytes()[:cut])
    frames, session = read_all(path)
    assert not session.complete and session.damage is None
    assert 0 < len(frames) < len(recorded)


@pytest.mark.parametrize("where", ["payload", "record header"])
def test_a_chunk_overwritten_by_garbage_is_a_clear_error_after_the_frames_before_it(tiny_session: Any,
                                                                                   where: str) -> None:
    path, recorded = tiny_session
    offset = chunk_offsets(path)[10]
    data = bytearray(path.read_bytes())
    start = offset + (60 if where == "payload" else 0)
    data[start:start + 40] = np.random.default_rng(5).integers(0, 256, 40, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(data))
    with open_session(path) as session:
        assert session.complete
        seen = []
        with pytest.raises(SessionDamagedError, match=f"chunk at byte {offset} is (damaged|overwritten)"):
            for item in session.frames():
                seen.append(item)
    assert 0 < len(seen) < len(recorded)
    assert [s.odom for s in seen] == [odom for _, odom, _ in recorded[: len(seen)]]


def test_a_ros2_bag_without_the_session_topics_is_refused(tmp_path: Path) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    String = store.types["std_msgs/msg/String"]
    with Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        writer.write(chatter, 42, store.serialize_cdr(String(data="hello"), "std_msgs/msg/String"))
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    with pytest.raises(NotASessionError, match=r"not a SlamDesk session: missing topic\(s\) /slamdesk/session.*"
                                               r"/camera/depth/image_raw.*topics in the file: /chatter"):
        open_session(mcap)
    with pytest.raises(NotASessionError, match="is a folder"):
        open_session(tmp_path / "bag")


@pytest.mark.parametrize(("content", "message"), [
    (b"", "the file is empty"),
    (b"t x y z\n0 1 2 3\n", "not an MCAP file"),
    (b"\x89MCAP0\r\n\x01", "ends inside the MCAP header"),
])
def test_a_file_that_is_not_a_bag_is_refused(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "s.mcap"
    path.write_bytes(content)
    with pytest.raises(NotASessionError, match=message):
        open_session(path)


def test_a_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        open_session(tmp_path / "nothing.mcap")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.floats(0.0, 1.0), spot=st.floats(0.0, 1.0), garbage=st.binary(min_size=1, max_size=64))
def test_no_damage_crashes_the_reader(tiny_bytes: bytes, cut: float, spot: float, garbage: bytes) -> None:
    data = bytearray(tiny_bytes[: int(len(tiny_bytes) * cut)])
    at = int(len(data) * spot)
    data[at:at + len(garbage)] = garbage
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.mcap"
        path.write_bytes(bytes(data))
        try:
            with open_session(path) as session:
                frames = list(session.frames())
                session.topics()
                session.param_changes()
                assert all(f.frame.depth_mm.shape == (24, 32) for f in frames)
        except SessionError:
            pass  # a reason was given: that is the point
