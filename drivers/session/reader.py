"""SessionReader: a recorded session read back as the records the live sources produce.

`frames()` yields one `SessionFrame` per recorded camera frame, with the exact
float64 stamps and odometry that were recorded, so a replay with the recorded
parameters repeats the live run. Seeking skips whole chunks by their time range.
An unfinished file (the recorder was killed) replays up to its last whole
chunk and says so in `damage`; a damaged chunk in a finished file raises
`SessionDamagedError` when it is reached, after the frames before it.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections.abc import Collection, Generator, Iterator
from contextlib import closing
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

from core.params import SlamParams
from core.records import DepthFrame, Intrinsics, OdomDelta, Pose2D, Scan, Truth
from drivers.session import messages, topics
from drivers.session.errors import NotASessionError, SessionDamagedError, SessionError
from drivers.session.mcap_reader import ChunkError, ChunkRef, McapReader, Message, NotMcapError

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SessionFrame:
    """One recorded camera frame: what the pipeline needs (as app.headless.FrameInput) and what was around it."""

    seq: int
    frame: DepthFrame
    odom: OdomDelta  # since the previous yielded frame (dropped images' odometry is folded in)
    intrinsics: Intrinsics
    truth: Pose2D | None = None  # simulator ground truth, world frame
    integrated: Pose2D | None = None  # the integrated odometry that was recorded with the frame
    people_xy_m: tuple[tuple[float, float], ...] = ()
    dropped_before: int = 0  # frames just before this one whose images the recorder dropped
    params: SlamParams | None = None  # parameters the operator changed to just before this frame, else None
    laser: Scan | None = None  # the latest /scan recorded since the previous yielded frame (laser frame)

    @property
    def truth_record(self) -> Truth | None:
        return None if self.truth is None else Truth(self.frame.stamp_s, self.truth, self.people_xy_m)


@dataclass(frozen=True, slots=True)
class TopicInfo:
    name: str
    msgtype: str
    count: int


@dataclass(frozen=True, slots=True)
class ParamChange:
    stamp_s: float
    params: SlamParams


@dataclass(frozen=True, slots=True)
class SessionEvent:
    stamp_s: float
    kind: str
    text: str


@dataclass
class _Group:
    """The messages of one frame seen since the previous commit record."""

    parts: dict[str, memoryview] = field(default_factory=dict)


class SessionReader:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise NotASessionError(f"{self.path}: is a folder; a session is one .mcap file")
        try:
            self._mcap = McapReader(self.path)
        except NotMcapError as error:
            raise NotASessionError(str(error)) from None
        try:
            self._check_topics()
            self.header, self.params, self.start_stamp_s = self._read_start()
        except BaseException:
            self._mcap.close()
            raise
        self.intrinsics = Intrinsics(**self.header["intrinsics"])
        self._intrinsics_cache: tuple[bytes, Intrinsics] | None = None
        self._prefetchers: set[threading.Event] = set()
        self.damage: str | None = self._mcap.damage
        if not self.complete:  # the caller reports it (complete, damage); a log line for the record only
            log.info("%s: unfinished recording (no index at the end)%s", self.path.name,
                        f": {self.damage}" if self.damage else "")

    # --- what the session is ---------------------------------------------------------------------
    @property
    def complete(self) -> bool:
        """True when the recorder finished the file (it has its index and footer)."""
        return self._mcap.indexed

    @property
    def source(self) -> str:
        return str(self.header.get("source", ""))

    @property
    def app_version(self) -> str:
        return str(self.header.get("app_version", ""))

    @property
    def metadata(self) -> dict[str, Any]:
        return dict(self.header.get("metadata") or {})

    @property
    def truth_landmarks_xy_m(self) -> NDArray[np.float64] | None:
        xy = self.header.get("truth_landmarks_xy_m")
        return None if xy is None else np.asarray(xy, dtype=float).reshape(-1, 2)

    @property
    def has_player_index(self) -> bool:
        """Whether the recorded camera marked people (the Kinect SDK, NiTE2, the simulator)."""
        if "has_player_index" in self.header:
            return bool(self.header["has_player_index"])
        with closing(self.frames()) as frames:
            first = next(frames, None)
        return first is not None and first.frame.player_index is not None

    @property
    def end_stamp_s(self) -> float:
        ends = [c.end_ns for c in self._mcap.chunks]
        return max(self.start_stamp_s, max(ends) * 1e-9 if ends else 0.0)

    @property
    def duration_s(self) -> float:
        """From the first record to the last, in seconds (what a scrub bar spans)."""
        return self.end_stamp_s - self.start_stamp_s

    @property
    def chunk_count(self) -> int:
        return len(self._mcap.chunks)

    def topics(self) -> list[TopicInfo]:
        """Every topic with its type and message count (a scan when the file has no statistics)."""
        counts = self._mcap.message_counts
        channels = self._mcap.channels
        if counts is None or not self.complete:
            counted: dict[int, int] = {cid: 0 for cid in channels}
            for message in self._messages(None):
                counted[message.channel.channel_id] = counted.get(message.channel.channel_id, 0) + 1
            counts, channels = counted, self._mcap.channels
        return [TopicInfo(c.topic, c.msgtype, counts.get(c.channel_id, 0)) for c in channels.values()]

    def param_changes(self) -> list[ParamChange]:
        """The parameters in force at the start and each change after it, in recording order (reads the file)."""
        return self.annotations()[0]

    def annotations(self) -> tuple[list[ParamChange], list[SessionEvent]]:
        """Parameter changes and robot events in one pass over the file."""
        changes: list[ParamChange] = []
        events: list[SessionEvent] = []
        for message in self._messages({topics.PARAMS.name, topics.EVENTS.name}):
            if message.channel.topic == topics.PARAMS.name:
                changes.append(self._param_change(message))
            else:
                value = self._json(message, ("stamp_s", "kind", "text"))
                events.append(SessionEvent(float(value["stamp_s"]), str(value["kind"]), str(value["text"])))
        return changes, events

    def params_at(self, session_s: float) -> SlamParams:
        """The parameters in force `session_s` seconds into the session (e.g. after a seek)."""
        in_force = self.params
        for change in self.param_changes():
            if change.stamp_s - self.start_stamp_s <= session_s:
                in_force = change.params
        return in_force

    def events(self) -> list[SessionEvent]:
        """Robot sensor and safety events, in recording order (reads the file)."""
        return self.annotations()[1]

    def _param_change(self, message: Message) -> ParamChange:
        value = self._json(message, ("stamp_s", "params"))
        if not isinstance(value["params"], dict):
            raise SessionError(f"{self.path}: malformed parameter record at {message.log_time_ns * 1e-9:.3f} s")
        return ParamChange(float(value["stamp_s"]), self._params_of(value["params"]))

    def _json(self, message: Message, keys: tuple[str, ...]) -> dict[str, Any]:
        try:
            value = messages.json_of(message.data)
            missing = [k for k in keys if k not in value]
            if missing:
                raise ValueError(f"no {', '.join(missing)}")
            return value
        except ValueError as error:
            raise SessionError(f"{self.path}: malformed {message.channel.topic} record at "
                               f"{message.log_time_ns * 1e-9:.3f} s: {error}") from None

    def cmd_vel(self) -> list[tuple[float, float, float]]:
        """(stamp_s, v_mps, omega_radps) of every teleop command (stamps rounded to nanoseconds)."""
        return [(m.log_time_ns * 1e-9, *messages.twist_of(m.data)) for m in self._messages({topics.CMD_VEL.name})]

    # --- frames ----------------------------------------------------------------------------------
    def frames(self, start_s: float = 0.0) -> Generator[SessionFrame, None, None]:
        """The frames from `start_s` seconds after the session start on, in recording order."""
        if not math.isfinite(start_s):
            raise ValueError(f"start time {start_s!r} is not a finite number")
        start_stamp_s = self.start_stamp_s + max(0.0, start_s)
        group = _Group()
        pending: OdomDelta | None = None
        changed: SlamParams | None = None
        laser: Scan | None = None
        dropped = 0
        initial = True
        for message in self._messages(None, start_stamp_s, prefetch=True):
            name = message.channel.topic
            if name != topics.FRAME.name:
                if name in _FRAME_PARTS:
                    group.parts[name] = message.data
                elif name == topics.SCAN.name:
                    laser = self._scan(message)
                elif name == topics.PARAMS.name:
                    if initial and start_s <= 0:
                        initial = False  # the set in force at the start is `self.params`, not a change
                        continue
                    changed = self._param_change(message).params
                continue
            commit = self._commit(message)
            parts, group = group.parts, _Group()
            if topics.ODOM_DELTA.name not in parts or topics.CAMERA_INFO.name not in parts:
                continue  # its first messages were before the chunk a seek started from
            if float(commit["frame_stamp_s"]) < start_stamp_s:
                continue
            odom = messages.odom_delta_of(parts[topics.ODOM_DELTA.name], float(commit["odom_stamp_s"]))
            if pending is not None:
                odom = pending.combined(odom)
            if not commit["image"]:
                pending, dropped = odom, dropped + 1  # the image was dropped: carry its motion to the next frame
                continue
            if topics.DEPTH.name not in parts:
                continue
            yield replace(self._frame(commit, parts, odom, dropped, changed), laser=laser)
            pending, dropped, changed, laser = None, 0, None, None
        if dropped:
            log.warning("%s: the last %d frames have no depth image (dropped while recording)", self.path.name,
                        dropped)

    def _scan(self, message: Message) -> Scan:
        try:
            return messages.scan_of(message.data)
        except (ValueError, TypeError, KeyError) as error:
            raise SessionError(f"{self.path}: malformed {topics.SCAN.name} record at "
                               f"{message.log_time_ns * 1e-9:.3f} s: {error}") from None

    def has_scans(self) -> bool:
        """Whether the session recorded laser scans on /scan."""
        return any(t.name == topics.SCAN.name and t.count > 0 for t in self.topics())

    def _commit(self, message: Message) -> dict[str, Any]:
        try:
            commit = messages.json_of(message.data)
            for key, kind in (("seq", int), ("frame_stamp_s", float), ("odom_stamp_s", float), ("image", bool)):
                if not isinstance(commit[key], kind | int if kind is float else kind):
                    raise ValueError(f"{key} is {commit[key]!r}")
        except (KeyError, ValueError) as error:
            raise SessionError(f"{self.path}: malformed frame record at {message.log_time_ns * 1e-9:.3f} s: "
                               f"{error}") from None
        return commit

    def _frame(self, commit: dict[str, Any], parts: dict[str, memoryview], odom: OdomDelta,
               dropped: int, params: SlamParams | None) -> SessionFrame:
        stamp_s = float(commit["frame_stamp_s"])
        try:
            frame = messages.depth_frame(parts[topics.DEPTH.name], stamp_s)
        except ValueError as error:
            raise SessionError(f"{self.path}: frame {commit['seq']}: {error}") from None
        if commit.get("player_index") is False:  # the camera gave none: the zero bits are not "nobody"
            frame = DepthFrame(frame.stamp_s, frame.depth_mm, None)
        truth = people = None
        if commit.get("truth_stamp_s") is not None and topics.TRUTH.name in parts:
            truth = messages.truth_pose_of(parts[topics.TRUTH.name])
            if topics.PEOPLE.name in parts:
                people = messages.people_of(parts[topics.PEOPLE.name])
        integrated = parts.get(topics.ODOM.name)
        return SessionFrame(int(commit["seq"]), frame, odom, self._intrinsics_of(parts[topics.CAMERA_INFO.name]),
                            truth, None if integrated is None else messages.odometry_pose(integrated),
                            people or (), dropped, params)

    def _intrinsics_of(self, data: memoryview) -> Intrinsics:
        raw = bytes(data)
        if self._intrinsics_cache is None or self._intrinsics_cache[0] != raw:
            self._intrinsics_cache = (raw, messages.intrinsics_of(raw))
        return self._intrinsics_cache[1]

    # --- chunks ----------------------------------------------------------------------------------
    def _messages(self, names: Collection[str] | None, start_stamp_s: float | None = None,
                  prefetch: bool = True) -> Iterator[Message]:
        chunks = self._mcap.chunks
        first = 0
        if start_stamp_s is not None:
            start_ns = math.floor(start_stamp_s * 1e9) - 1
            later = [i for i, c in enumerate(chunks) if c.end_ns >= start_ns]
            # One chunk early: a frame's first messages may sit in the chunk before its commit record.
            first = max(0, later[0] - 1) if later else len(chunks)
        for chunk, raw in self._loaded(chunks[first:], prefetch):
            batch = self._parse(chunk, raw)
            if batch is None:
                return
            for message in batch:
                if names is None or message.channel.topic in names:
                    yield message

    def _loaded(self, chunks: list[ChunkRef], prefetch: bool) -> Iterator[tuple[ChunkRef, bytes | ChunkError]]:
        """Chunks decompressed, by a thread that keeps two ahead (zstd releases the GIL) when `prefetch`."""
        if not prefetch or len(chunks) < 2:
            for chunk in chunks:
                yield chunk, self._load(chunk, None)
            return
        ahead: queue.Queue[tuple[ChunkRef, bytes | ChunkError] | None] = queue.Queue(maxsize=2)
        stop = threading.Event()
        self._prefetchers.add(stop)  # close() stops it even if the caller abandons the iterator

        def load() -> None:
            def put(item: tuple[ChunkRef, bytes | ChunkError] | None) -> bool:
                while not stop.is_set():
                    try:
                        ahead.put(item, timeout=0.1)
                        return True
                    except queue.Full:
                        continue
                return False

            with self._mcap.open_file() as file:
                for chunk in chunks:
                    item = (chunk, self._load(chunk, file))
                    if not put(item) or isinstance(item[1], ChunkError):
                        return
            put(None)

        thread = threading.Thread(target=load, name=f"session-prefetch {self.path.name}", daemon=True)
        thread.start()
        try:
            while (item := ahead.get()) is not None:
                yield item
                if isinstance(item[1], ChunkError):
                    return
        finally:
            stop.set()
            self._prefetchers.discard(stop)
            thread.join()

    def _load(self, chunk: ChunkRef, file: BinaryIO | None) -> bytes | ChunkError:
        try:
            return self._mcap.load_chunk(chunk, file)
        except ChunkError as error:
            return error

    def _parse(self, chunk: ChunkRef, raw: bytes | ChunkError) -> list[Message] | None:
        """The chunk's messages; None when an unfinished file's damage is reached (reading stops there)."""
        try:
            if isinstance(raw, ChunkError):
                raise raw
            return self._mcap.parse_chunk(chunk, raw)
        except ChunkError as error:
            if self.complete:
                raise SessionDamagedError(f"{self.path}: {error}") from None
            self.damage = str(error)
            log.warning("%s: unfinished recording, reading stops at the damage: %s", self.path.name, error)
            return None

    # --- opening ---------------------------------------------------------------------------------
    def _check_topics(self) -> None:
        found = {c.topic: c.msgtype for c in self._mcap.channels.values()}
        missing = [t.name for t in topics.REQUIRED if t.name not in found]
        if missing:
            have = ", ".join(sorted(found)) or "none"
            raise NotASessionError(f"{self.path}: not a SlamDesk session: missing topic(s) {', '.join(missing)} "
                                   f"(topics in the file: {have})")
        for t in topics.REQUIRED:
            if found[t.name] != t.msgtype:
                raise NotASessionError(f"{self.path}: topic {t.name} is {found[t.name]}, expected {t.msgtype}")

    def _read_start(self) -> tuple[dict[str, Any], SlamParams, float]:
        header: dict[str, Any] | None = None
        for chunk in self._mcap.chunks[:4]:
            batch = self._parse(chunk, self._load(chunk, None))
            for message in batch or ():
                if message.channel.topic == topics.SESSION.name:
                    header = self._json(message, ("format",))
                elif message.channel.topic == topics.PARAMS.name and header is not None:
                    self._check_header(header)
                    change = self._param_change(message)
                    return header, change.params, change.stamp_s
            if batch is None:
                break
        why = f" ({self._mcap.damage})" if self._mcap.damage else ""
        raise SessionError(f"{self.path}: no session header and parameters: the recording was cut off before its "
                           f"first chunk{why}")

    def _check_header(self, header: dict[str, Any]) -> None:
        if header.get("format") != topics.FORMAT_NAME:
            raise NotASessionError(f"{self.path}: not a SlamDesk session (format {header.get('format')!r})")
        version = header.get("format_version")
        if not isinstance(version, int) or version > topics.FORMAT_VERSION:
            raise SessionError(f"{self.path}: session format version {version!r} is newer than this SlamDesk reads "
                               f"({topics.FORMAT_VERSION}); update SlamDesk")
        try:
            Intrinsics(**header["intrinsics"])
        except (KeyError, TypeError) as error:
            raise SessionError(f"{self.path}: session header has no valid intrinsics ({error})") from None

    def _params_of(self, tree: dict[str, Any]) -> SlamParams:
        """Recorded parameters; sections or fields this version does not know are dropped with a warning."""
        known = SlamParams().to_dict()
        kept = {s: {k: v for k, v in values.items() if k in known[s]} for s, values in tree.items() if s in known}
        unknown = sorted({f"{s}.{k}" for s, values in tree.items() for k in values if s not in known
                          or k not in known[s]})
        if unknown:
            log.warning("%s: ignoring parameters this version does not know: %s", self.path.name, ", ".join(unknown))
        try:
            return SlamParams.from_dict(kept)
        except ValueError as error:
            raise SessionError(f"{self.path}: recorded parameters are invalid: {error}") from None

    # --- lifetime --------------------------------------------------------------------------------
    def close(self) -> None:
        for stop in list(self._prefetchers):
            stop.set()
        self._mcap.close()

    def __enter__(self) -> SessionReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


_FRAME_PARTS = frozenset(t.name for t in (topics.DEPTH, topics.CAMERA_INFO, topics.ODOM_DELTA, topics.ODOM,
                                          topics.TRUTH, topics.PEOPLE))


def open_session(path: str | Path) -> SessionReader:
    """Open a recorded session; bad files raise SessionError (a ValueError) or OSError with the reason."""
    return SessionReader(path)
