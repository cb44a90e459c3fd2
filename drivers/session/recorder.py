"""SessionRecorder: taps a live source and writes the session on its own thread.

Callers (a driver thread, the SLAM worker, the GUI for teleop) only append to a
queue, so nothing they do waits for the disk. The queue is bounded in depth
images: when `queue_frames` images are waiting, a new frame's image is dropped
and counted (`dropped_frames`), but its odometry is still written, so a replay
keeps the motion exact and knows where the gap is.
"""

from __future__ import annotations

import datetime
import logging
import math
import threading
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.params import SlamParams
from core.records import DepthFrame, Intrinsics, Landmark, OdomDelta, Pose2D, Scan, Truth
from drivers.session import messages, topics
from drivers.session.mcap_writer import McapWriter

log = logging.getLogger(__name__)

CHUNK_BYTES = 4 << 20  # about 7 Kinect frames: what a kill can lose, and the unit a reader decompresses
MAX_CHUNK_AGE_S = 1.0  # a slow stream (no camera) is still on disk within a second


@dataclass(frozen=True, slots=True)
class _Frame:
    frame: DepthFrame | None  # None: the image was dropped
    frame_stamp_s: float
    odom: OdomDelta
    integrated: Pose2D | None
    truth: Truth | None


@dataclass(frozen=True, slots=True)
class _Message:
    topic: topics.Topic
    stamp_s: float
    data: Any  # what messages.* turns into CDR on the writer thread


class SessionRecorder:
    """Records one session to `path` (a single .mcap file); thread-safe, never blocks its callers."""

    def __init__(self, path: str | Path, *, source: str, app_version: str, params: SlamParams,
                 intrinsics: Intrinsics, queue_frames: int = 120, metadata: Mapping[str, Any] | None = None,
                 truth_landmarks_xy_m: Sequence[tuple[float, float]] | NDArray[np.float64] | None = None,
                 has_player_index: bool | None = None, overwrite: bool = False,
                 chunk_bytes: int = CHUNK_BYTES, max_chunk_age_s: float = MAX_CHUNK_AGE_S,
                 compression_level: int = 3) -> None:
        if queue_frames < 1:
            raise ValueError(f"queue_frames: expected at least 1, got {queue_frames}")
        self.path = Path(path)
        self._intrinsics = intrinsics
        self._queue_frames = queue_frames
        self._chunk_bytes = chunk_bytes
        self._max_chunk_age_s = max_chunk_age_s
        self._header = self._session_header(source, app_version, intrinsics, metadata, truth_landmarks_xy_m)
        if has_player_index is not None:  # else each frame says whether it has one
            self._header["has_player_index"] = bool(has_player_index)
        messages.json_string(self._header)  # metadata that JSON cannot hold fails here, not on the writer thread
        self._schemas: dict[str, int] = {}
        self._committed = 0
        self._initial_params = params
        self._file = self.path.open("wb" if overwrite else "xb")
        try:
            self._writer = McapWriter(self._file, library=f"slamdesk {app_version} (rosbags {_rosbags_version()})",
                                      compression_level=compression_level)
            self._channels = {t.name: self._declare(t, in_chunk=False) for t in topics.CORE}
            self._writer.flush()
        except BaseException:
            self._file.close()
            raise
        self._items: deque[_Frame | _Message] = deque()
        self._cond = threading.Condition()
        self._images_queued = 0
        self._frames = 0
        self._dropped = 0
        self._closing = False
        self._error: BaseException | None = None
        self._started = False
        self._integrated = Pose2D(0.0, 0.0, 0.0)
        self._last_odom_stamp_s: float | None = None
        self._thread = threading.Thread(target=self._run, name=f"session-writer {self.path.name}")
        self._thread.start()

    # --- what callers see ------------------------------------------------------------------------
    @property
    def dropped_frames(self) -> int:
        """Depth images not written because the writer fell behind (their odometry was kept)."""
        return self._dropped

    @property
    def recorded_frames(self) -> int:
        """Frames offered to `record_frame` so far (written, queued or dropped)."""
        return self._frames

    @property
    def queued_frames(self) -> int:
        """Depth images waiting for the writer (the backlog a status bar can show)."""
        return self._images_queued

    @property
    def bytes_written(self) -> int:
        """Bytes handed to the OS so far (everything up to the last closed chunk survives a kill)."""
        return self._writer.bytes_written

    @property
    def error(self) -> BaseException | None:
        """Why the writer stopped, if it failed (the file is readable up to its last chunk)."""
        return self._error

    def record_frame(self, frame: DepthFrame, odom: OdomDelta, integrated: Pose2D | None = None,
                     truth: Truth | None = None) -> None:
        """One camera frame with the odometry since the previous one; `integrated` defaults to the sum of deltas."""
        if frame.depth_mm.shape != (self._intrinsics.height_px, self._intrinsics.width_px):
            raise ValueError(f"depth frame is {frame.depth_mm.shape[1]}x{frame.depth_mm.shape[0]}, the session's "
                             f"camera is {self._intrinsics.width_px}x{self._intrinsics.height_px}")
        for stamp in (frame.stamp_s, odom.stamp_s) + ((truth.stamp_s,) if truth else ()):
            messages.stamp_ns(stamp)
        if not all(math.isfinite(v) for v in (odom.dx_m, odom.dy_m, odom.dyaw_rad)):
            raise ValueError(f"odometry delta at {odom.stamp_s} s is not finite")
        with self._cond:
            if self._closing:  # a late frame from a source thread racing the stop: nothing to write it to
                log.debug("%s: frame at %.3f s after close, not recorded", self.path.name, frame.stamp_s)
                return
            self._frames += 1
            keep = self._error is None and self._images_queued < self._queue_frames
            if keep:
                self._images_queued += 1
            else:
                self._dropped += 1
                if self._dropped == 1 or self._dropped % 30 == 0:
                    log.warning("%s: session writer is behind, %d depth frames dropped so far",
                                self.path.name, self._dropped)
            self._items.append(_Frame(frame if keep else None, frame.stamp_s, odom, integrated, truth))
            self._cond.notify()

    def record_cmd_vel(self, stamp_s: float, v_mps: float, omega_radps: float) -> None:
        self._put(topics.CMD_VEL, stamp_s, (float(v_mps), float(omega_radps)))

    def record_params(self, stamp_s: float, params: SlamParams) -> None:
        """A parameter change, in force from `stamp_s` on."""
        self._put(topics.PARAMS, stamp_s, {"stamp_s": stamp_s, "params": params.to_dict()})

    def record_event(self, stamp_s: float, kind: str, text: str) -> None:
        """A robot sensor or safety event (bump, cliff, wheel drop, link lost, e-stop ...)."""
        self._put(topics.EVENTS, stamp_s, {"stamp_s": stamp_s, "kind": str(kind), "text": str(text)})

    def record_slam(self, stamp_s: float, pose: Pose2D, pose_cov: NDArray[np.float64],
                    landmarks: Sequence[Landmark]) -> None:
        """Optional SLAM outputs, for viewing the session in other tools (replays recompute them)."""
        self._put(topics.SLAM_POSE, stamp_s, (pose, np.array(pose_cov, dtype=float).reshape(3, 3)))
        self._put(topics.SLAM_LANDMARKS, stamp_s, tuple(landmarks))

    def record_scan(self, scan: Scan, frame_id: str = messages.LASER_FRAME) -> None:
        """A laser scan on /scan (sensor_msgs/LaserScan), in its laser's frame; uneven beams are a ValueError."""
        messages.scan_increment(scan)
        self._put(topics.SCAN, scan.stamp_s, (scan, frame_id))

    def close(self, wait: bool = True) -> None:
        """Write what is queued, then the index and footer; raises OSError if writing failed."""
        with self._cond:
            self._closing = True
            self._cond.notify()
        if not wait:
            return
        self._thread.join()
        if self._error is not None:
            raise OSError(f"{self.path}: recording failed: {self._error}") from self._error

    def __enter__(self) -> SessionRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # --- the writer thread -----------------------------------------------------------------------
    def _put(self, topic: topics.Topic, stamp_s: float, data: Any) -> None:
        messages.stamp_ns(stamp_s)
        with self._cond:
            if self._error is None and not self._closing:
                self._items.append(_Message(topic, stamp_s, data))
                self._cond.notify()

    def _run(self) -> None:
        chunk_started: float | None = None
        try:
            while True:
                with self._cond:
                    if not self._items and not self._closing:
                        timeout = None if chunk_started is None else max(
                            0.0, self._max_chunk_age_s - (time.monotonic() - chunk_started))
                        self._cond.wait(timeout)
                    batch = list(self._items)
                    self._items.clear()
                    closing = self._closing
                for item in batch:
                    self._write(item)
                    if isinstance(item, _Frame) and item.frame is not None:
                        with self._cond:
                            self._images_queued -= 1
                    if self._writer.pending_bytes >= self._chunk_bytes:
                        self._writer.close_chunk()
                if self._writer.pending_bytes == 0:
                    chunk_started = None
                elif chunk_started is None:
                    chunk_started = time.monotonic()
                elif time.monotonic() - chunk_started >= self._max_chunk_age_s:
                    self._writer.close_chunk()
                    chunk_started = None
                if closing and not batch:
                    break
            if not self._started:
                self._start(0.0)
            self._writer.finish()
        except Exception as error:  # disk full, permission ... : keep what is on disk, report on close
            log.exception("%s: session writer failed", self.path)
            with self._cond:
                self._error = error
                self._items.clear()
        finally:
            self._file.close()

    def _start(self, stamp_s: float) -> None:
        """The header and the initial parameters, stamped with the first record's time, in their own chunk."""
        self._started = True
        ns = messages.stamp_ns(stamp_s)
        self._message(topics.SESSION, ns, messages.json_string(self._header))
        params = {"stamp_s": stamp_s, "params": self._initial_params.to_dict()}
        self._message(topics.PARAMS, ns, messages.json_string(params))
        self._writer.close_chunk()

    def _write(self, item: _Frame | _Message) -> None:
        if not self._started:
            self._start(item.frame_stamp_s if isinstance(item, _Frame) else item.stamp_s)
        if isinstance(item, _Frame):
            self._write_frame(item)
            return
        ns = messages.stamp_ns(item.stamp_s)
        topic, data = item.topic, item.data
        if topic is topics.CMD_VEL:
            payload = messages.twist(*data)
        elif topic is topics.SLAM_POSE:
            payload = messages.slam_pose(data[0], data[1], ns)
        elif topic is topics.SLAM_LANDMARKS:
            payload = messages.landmark_markers(data, ns)
        elif topic is topics.SCAN:
            payload = messages.laser_scan(data[0], ns, data[1])
        else:
            payload = messages.json_string(data)
        self._message(topic, ns, payload)

    def _write_frame(self, item: _Frame) -> None:
        odom = item.odom
        frame_ns = messages.stamp_ns(item.frame_stamp_s)
        odom_ns = messages.stamp_ns(odom.stamp_s)
        if item.frame is not None:
            self._message(topics.DEPTH, frame_ns, messages.depth_image(item.frame, frame_ns))
        self._message(topics.CAMERA_INFO, frame_ns, messages.camera_info(self._intrinsics, frame_ns))
        self._message(topics.ODOM_DELTA, odom_ns, messages.odom_delta(odom, odom_ns))
        self._integrated = item.integrated or self._integrated.compose(odom.as_pose())
        dt = None if self._last_odom_stamp_s is None else odom.stamp_s - self._last_odom_stamp_s
        self._last_odom_stamp_s = odom.stamp_s
        self._message(topics.ODOM, odom_ns, messages.odometry(self._integrated, odom, dt, odom_ns))
        truth = item.truth
        if truth is not None:
            truth_ns = messages.stamp_ns(truth.stamp_s)
            self._message(topics.TRUTH, truth_ns, messages.truth_pose(truth.pose, truth_ns))
            self._message(topics.PEOPLE, truth_ns, messages.people(truth.people_xy_m, truth_ns))
        commit = {"seq": self._committed, "frame_stamp_s": item.frame_stamp_s, "odom_stamp_s": odom.stamp_s,
                  "truth_stamp_s": truth.stamp_s if truth else None, "image": item.frame is not None,
                  "player_index": item.frame is not None and item.frame.player_index is not None}
        self._committed += 1
        self._message(topics.FRAME, frame_ns, messages.json_string(commit))

    def _message(self, topic: topics.Topic, ns: int, payload: bytes) -> None:
        channel = self._channels.get(topic.name)
        if channel is None:
            channel = self._channels[topic.name] = self._declare(topic, in_chunk=True)
        self._writer.write_message(channel, ns, payload)

    def _declare(self, topic: topics.Topic, in_chunk: bool) -> int:
        schema = self._schemas.get(topic.msgtype)
        if schema is None:
            schema = self._writer.add_schema(topic.msgtype, messages.definition(topic.msgtype), in_chunk=in_chunk)
            self._schemas[topic.msgtype] = schema
        return self._writer.add_channel(topic.name, schema, in_chunk=in_chunk)

    @staticmethod
    def _session_header(source: str, app_version: str, intrinsics: Intrinsics, metadata: Mapping[str, Any] | None,
                        truth_landmarks: Sequence[tuple[float, float]] | NDArray[np.float64] | None) -> dict[str, Any]:
        landmarks = None if truth_landmarks is None else np.asarray(truth_landmarks, dtype=float).reshape(-1, 2)
        return {
            "format": topics.FORMAT_NAME, "format_version": topics.FORMAT_VERSION,
            "app_version": app_version, "source": source,
            "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "intrinsics": messages.intrinsics_dict(intrinsics),
            "metadata": dict(metadata or {}),
            "truth_landmarks_xy_m": None if landmarks is None else landmarks.tolist(),
            "topics": {t.name: t.doc for t in topics.ALL},
        }


def _rosbags_version() -> str:
    try:
        return importlib_metadata.version("rosbags")
    except importlib_metadata.PackageNotFoundError:
        return "unknown"
