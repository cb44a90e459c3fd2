"""OpenNI2 backend (the `openni` package), with the NiTE2 user tracker for the player index.

Depth only: `openni2.initialize(redist)`, `Device.open_any()`,
`create_depth_stream()`, `start()`, `read_frame().get_buffer_as_uint16()`.
With NiTE2: `nite2.initialize()`, `UserTracker(device)`, and per frame
`read_frame()`, whose depth frame and user map (the struct field
`frame.userMap`: `pixels`, `width`, `height`, `stride` in bytes; the binding
has no `get_user_map()`) belong to the same instant. NiTE user ids (1, 2, ...)
become player indices 1-6 as in the Kinect SDK.

Untested on hardware: the adapter is tested against fakes of the documented API.
"""

from __future__ import annotations

import ctypes
import importlib
import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.records import DepthFrame, Intrinsics, frozen_array
from drivers.kinect.errors import KinectError, KinectUnavailable
from drivers.kinect.grabber import FrameGrabber, GrabbedFrames, call_with_timeout
from drivers.kinect.source import DEFAULT_STALL_S, KINECT_V1_INTRINSICS, KinectSource

log = logging.getLogger(__name__)

INSTALL_HINT = ("install the OpenNI2 runtime and its Python binding (pip install 'slamdesk[openni2]', i.e. "
                "pip install openni) and pass the folder holding OpenNI2.dll / libOpenNI2.so as the OpenNI2 "
                "redist (or set OPENNI2_REDIST); a Kinect v1 on Linux also needs the OpenNI2-FreenectDriver")
NO_DEVICE_HINT = ("OpenNI2 found no depth camera: check the USB cable and the Kinect's power supply; "
                  "a Kinect v1 needs the OpenNI2-FreenectDriver (Linux) or the Kinect SDK driver (Windows) "
                  "in the redist's OpenNI2/Drivers folder")
NITE_HINT = ("NiTE2 is not available, so the camera gives no player index: install NiTE2 and pass its redist "
             "folder (with NiTE2.dll / libNiTE2.so and its NiTE2 data folder) or set NITE2_REDIST")
NITE_MODES = ("auto", "require", "off")


class OpenNI2Source(GrabbedFrames, KinectSource):
    name = "openni2"

    def __init__(self, redist: str | None = None, nite: str = "auto", nite_redist: str | None = None,
                 intrinsics: Intrinsics = KINECT_V1_INTRINSICS, stall_s: float = DEFAULT_STALL_S,
                 first_frame_s: float = 5.0, library: Any | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        """`nite`: "auto" uses NiTE2 when it loads, "require" fails without it, "off" never tries it.

        `library` stands in for the `openni` package (attributes `openni2` and `nite2`), for tests.
        """
        super().__init__()
        if nite not in NITE_MODES:
            raise ValueError(f"nite must be one of {', '.join(NITE_MODES)}, got {nite!r}")
        self._redist = redist
        self._nite = nite
        self._nite_redist = nite_redist
        self._intrinsics = intrinsics
        self._stall_s = stall_s
        self._first_frame_s = first_frame_s
        self._library = library
        self._clock = clock
        self._openni2: Any = None
        self._nite2: Any = None
        self._device: Any = None
        self._stream: Any = None
        self._tracker: Any = None
        self._grabber: FrameGrabber | None = None
        self._pending: DepthFrame | None = None

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def has_player_index(self) -> bool:
        """True once open with NiTE2's user tracker running (before open: whether NiTE2 is required)."""
        return self._tracker is not None if self.is_open else self._nite == "require"

    def _open(self) -> None:
        openni2 = self._module("openni2")
        try:
            openni2.initialize(self._redist) if self._redist else openni2.initialize()
        except Exception as error:
            raise KinectUnavailable(f"openni2: OpenNI2 did not load ({error}); {INSTALL_HINT}") from error
        self._openni2 = openni2
        try:
            try:
                self._device = openni2.Device.open_any()
            except Exception as error:
                raise KinectUnavailable(f"openni2: {NO_DEVICE_HINT} ({error})") from error
            self._tracker = self._start_tracker() if self._nite != "off" else None
            if self._tracker is None:
                self._stream = self._start_depth_stream()
            grabber = FrameGrabber(self._grab, self.name, self._stall_s, self._first_frame_s, self._clock)
            grabber.start()
            self._grabber = grabber
            try:
                self._pending = grabber.next_frame(self._first_frame_s)
            except KinectError as error:
                raise KinectUnavailable(f"openni2: the camera opened but sent no depth ({error})") from error
        except BaseException:
            self._shutdown()
            raise

    def _module(self, name: str) -> Any:
        if self._library is not None:
            module = getattr(self._library, name, None)
            if module is None:
                raise KinectUnavailable(f"openni2: the binding has no {name} module; {INSTALL_HINT}")
            return module
        try:
            return importlib.import_module(f"openni.{name}")
        except ImportError as error:
            hint = INSTALL_HINT if name == "openni2" else NITE_HINT
            raise KinectUnavailable(f"openni2: the Python module 'openni.{name}' is missing; {hint}") from error

    def _start_tracker(self) -> Any:
        try:
            nite2 = self._module("nite2")
            nite2.initialize(self._nite_redist) if self._nite_redist else nite2.initialize()
            tracker = nite2.UserTracker(self._device)
        except Exception as error:
            if self._nite == "require":
                raise KinectUnavailable(f"openni2: {NITE_HINT} ({error})") from error
            log.warning("openni2: %s (%s); people will be found by segmentation", NITE_HINT, error)
            return None
        self._nite2 = nite2
        log.info("openni2: NiTE2 user tracker running; frames carry a player index")
        return tracker

    def _start_depth_stream(self) -> Any:
        openni2 = self._openni2
        stream = self._device.create_depth_stream()
        if stream is None:
            raise KinectUnavailable(f"openni2: the device has no depth sensor; {NO_DEVICE_HINT}")
        k = self._intrinsics
        try:  # millimetres at the resolution of the intrinsics; a driver that refuses keeps its default
            stream.set_video_mode(openni2.VideoMode(pixelFormat=openni2.PIXEL_FORMAT_DEPTH_1_MM,
                                                    resolutionX=k.width_px, resolutionY=k.height_px, fps=30))
        except Exception as error:  # noqa: BLE001 - logged; a wrong size is caught per frame
            log.warning("openni2: could not set the 1 mm %dx%d depth mode: %s", k.width_px, k.height_px, error)
        stream.start()
        return stream

    def _close(self) -> None:
        self._shutdown()

    def _shutdown(self) -> None:
        grabber, self._grabber = self._grabber, None
        stuck = grabber is not None and not grabber.stop()
        if not stuck:
            for obj, method in ((self._stream, "stop"), (self._tracker, "close"), (self._device, "close")):
                if obj is not None:
                    call_with_timeout(getattr(obj, method, None), 1.0, self.name)
            for module in (self._nite2, self._openni2):
                if module is not None:
                    call_with_timeout(getattr(module, "unload", None), 1.0, self.name)
        self._stream = self._tracker = self._device = None
        self._nite2 = self._openni2 = None

    def _grab(self) -> DepthFrame:
        if self._tracker is not None:
            frame = self._tracker.read_frame()
            depth = self._depth_of(frame.get_depth_frame())
            return DepthFrame(self._clock(), frozen_array(depth), frozen_array(player_index_of(frame.userMap,
                                                                                                 depth.shape)))
        return DepthFrame(self._clock(), frozen_array(self._depth_of(self._stream.read_frame())), None)

    def _depth_of(self, frame: Any) -> NDArray[np.uint16]:
        k = self._intrinsics
        width, height = int(frame.width), int(frame.height)
        if (height, width) != (k.height_px, k.width_px):
            raise ValueError(f"depth frame is {width}x{height}, expected {k.width_px}x{k.height_px}")
        buffer = np.frombuffer(frame.get_buffer_as_uint16(), dtype=np.uint16)
        stride_px = int(getattr(frame, "stride", 0) or 2 * width) // 2
        if buffer.size < height * stride_px:
            raise ValueError(f"depth buffer holds {buffer.size} pixels, expected {height * stride_px}")
        return buffer[: height * stride_px].reshape(height, stride_px)[:, :width].copy()


def player_index_of(user_map: Any, shape: tuple[int, ...]) -> NDArray[np.uint8]:
    """NiTE2's user map (`pixels` pointer, `width`, `height`, `stride` bytes) as Kinect SDK player indices."""
    width, height, stride = int(user_map.width), int(user_map.height), int(user_map.stride)
    if (height, width) != tuple(shape):
        raise ValueError(f"user map is {width}x{height}, the depth frame {shape[1]}x{shape[0]}")
    item = ctypes.sizeof(ctypes.c_short)  # NiteUserId
    stride_px = stride // item if stride else width
    if not user_map.pixels:
        raise ValueError("user map has no pixels")
    ids = np.ctypeslib.as_array(user_map.pixels, shape=(height, stride_px))[:, :width].astype(np.int32)
    # NiTE numbers users 1, 2, ... without bound; the SDK layout has three bits (1-6).
    return np.where(ids > 0, (ids - 1) % 6 + 1, 0).astype(np.uint8)
