"""Fakes of libfreenect's and OpenNI2/NiTE2's Python bindings, following their documented APIs.

freenect: `sync_get_depth(index, format=DEPTH_MM)` -> `(uint16[480, 640], timestamp)` or None; `sync_stop()`.
openni: `openni2.initialize(dirs)`, `Device.open_any()`, `create_depth_stream()`, `set_video_mode(VideoMode(...))`,
`start()`, `read_frame()` -> a frame with `width`, `height`, `stride` (bytes) and `get_buffer_as_uint16()`
(a ctypes array over the frame's memory), `unload()`; `nite2.initialize(dirs)`, `UserTracker(device)`,
`read_frame()` -> a frame with the struct `userMap` (`pixels` = POINTER(c_short), `width`, `height`,
`stride` bytes) and `get_depth_frame()`.
"""

from __future__ import annotations

import ctypes
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

H, W = 480, 640


def depth_image(value_mm: int, seq: int = 0) -> np.ndarray:
    image = np.full((H, W), value_mm, dtype=np.uint16)
    image[0, 0] = seq  # tells frames apart
    return image


class FakeFreenect:
    """A scripted libfreenect: `script(call_index)` says what the n-th sync_get_depth does."""

    DEPTH_MM = 5
    DEPTH_11BIT = 0

    def __init__(self, script: Callable[[int], object]) -> None:
        self.script = script
        self.calls = 0
        self.formats: list[int] = []
        self.stopped = threading.Event()
        self.release = threading.Event()  # lets a "hung" call return at teardown

    def sync_get_depth(self, index: int = 0, format: int = 0) -> tuple[np.ndarray, int] | None:  # noqa: A002
        n = self.calls
        self.calls += 1
        self.formats.append(format)
        action = self.script(n)
        if isinstance(action, str) and action == "hang":  # "USB camera marked dead": the call never returns
            self.release.wait()
            return None
        if action is None:
            return None
        if isinstance(action, BaseException):
            raise action
        return action, 1000 * n  # type: ignore[return-value]

    def sync_stop(self) -> None:
        self.stopped.set()


@pytest.fixture
def hung_freenects() -> Iterator[list[FakeFreenect]]:
    """Fakes registered here are released at teardown, so no thread stays blocked after the test."""
    fakes: list[FakeFreenect] = []
    yield fakes
    for fake in fakes:
        fake.release.set()


class NiteUserMap(ctypes.Structure):
    _fields_ = [("pixels", ctypes.POINTER(ctypes.c_short)), ("width", ctypes.c_int), ("height", ctypes.c_int),
                ("stride", ctypes.c_int)]


def user_map(ids: np.ndarray, pad_px: int = 0) -> tuple[NiteUserMap, Any]:
    """A NiTE user map over padded rows; returns the struct and the buffer that must outlive it."""
    h, w = ids.shape
    padded = np.zeros((h, w + pad_px), dtype=np.int16)
    padded[:, :w] = ids
    buffer = (ctypes.c_short * padded.size)(*padded.ravel().tolist())
    struct = NiteUserMap(ctypes.cast(buffer, ctypes.POINTER(ctypes.c_short)), w, h, 2 * (w + pad_px))
    return struct, buffer


class FakeVideoFrame:
    def __init__(self, depth: np.ndarray, pad_px: int = 0, timestamp_us: int = 0) -> None:
        h, w = depth.shape
        padded = np.zeros((h, w + pad_px), dtype=np.uint16)
        padded[:, :w] = depth
        self._buffer = (ctypes.c_uint16 * padded.size).from_buffer_copy(padded.tobytes())
        self.width, self.height, self.stride = w, h, 2 * (w + pad_px)
        self.timestamp = timestamp_us
        self.dataSize = ctypes.sizeof(self._buffer)

    def get_buffer_as_uint16(self) -> Any:
        return self._buffer


@dataclass
class FakeStream:
    frames: Callable[[int], FakeVideoFrame]
    modes: list[dict[str, int]] = field(default_factory=list)
    started: bool = False
    stopped: bool = False
    reads: int = 0

    def set_video_mode(self, mode: dict[str, int]) -> None:
        self.modes.append(mode)

    def start(self) -> None:
        self.started = True

    def stop(self) -> None:
        self.stopped = True

    def read_frame(self) -> FakeVideoFrame:
        self.reads += 1
        return self.frames(self.reads - 1)


class FakeDevice:
    def __init__(self, stream: FakeStream | None) -> None:
        self.stream = stream
        self.closed = False

    def create_depth_stream(self) -> FakeStream | None:
        return self.stream

    def close(self) -> None:
        self.closed = True


class FakeOpenNI2:
    PIXEL_FORMAT_DEPTH_1_MM = 100

    def __init__(self, device: FakeDevice | None, init_error: Exception | None = None) -> None:
        self._device = device
        self._init_error = init_error
        self.initialized_with: list[object] = []
        self.unloaded = False
        outer = self

        class Device:
            @staticmethod
            def open_any() -> FakeDevice:
                if outer._device is None:
                    raise RuntimeError("DeviceOpen using default: no devices found")
                return outer._device

        self.Device = Device

    @staticmethod
    def VideoMode(**kwargs: int) -> dict[str, int]:  # noqa: N802 - the binding's name (a ctypes struct)
        return kwargs

    def initialize(self, dll_directories: object = None) -> None:
        self.initialized_with.append(dll_directories)
        if self._init_error is not None:
            raise self._init_error

    def unload(self) -> None:
        self.unloaded = True


class FakeUserTrackerFrame:
    def __init__(self, depth: FakeVideoFrame, ids: np.ndarray, pad_px: int = 0) -> None:
        self.userMap, self._keep = user_map(ids, pad_px)
        self._depth = depth

    def get_depth_frame(self) -> FakeVideoFrame:
        return self._depth


class FakeNiTE2:
    def __init__(self, frames: Callable[[int], FakeUserTrackerFrame], tracker_error: Exception | None = None) -> None:
        self._frames = frames
        self._error = tracker_error
        self.unloaded = False
        outer = self

        class UserTracker:
            def __init__(self, device: FakeDevice) -> None:
                if outer._error is not None:
                    raise outer._error
                self.device = device
                self.reads = 0
                self.closed = False

            def read_frame(self) -> FakeUserTrackerFrame:
                self.reads += 1
                return outer._frames(self.reads - 1)

            def close(self) -> None:
                self.closed = True

        self.UserTracker = UserTracker

    def initialize(self, dll_directories: object = None) -> None:
        pass

    def unload(self) -> None:
        self.unloaded = True


@dataclass
class FakeOpenNI:
    """Stands in for the `openni` package: its `openni2` and `nite2` modules."""

    openni2: FakeOpenNI2
    nite2: FakeNiTE2 | None = None


@pytest.fixture
def fakes() -> Any:
    """The fake classes, for tests (conftest modules cannot be imported by name under importlib mode)."""
    import types

    return types.SimpleNamespace(
        FakeFreenect=FakeFreenect, FakeOpenNI=FakeOpenNI, FakeOpenNI2=FakeOpenNI2, FakeNiTE2=FakeNiTE2,
        FakeDevice=FakeDevice, FakeStream=FakeStream, FakeVideoFrame=FakeVideoFrame,
        FakeUserTrackerFrame=FakeUserTrackerFrame, depth_image=depth_image, user_map=user_map, H=H, W=W,
    )
