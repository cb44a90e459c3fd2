"""libfreenect (OpenKinect) backend: `freenect.sync_get_depth(index, format=DEPTH_MM)`.

libfreenect gives depth only, no player index, so people are found by
segmentation (core.people). The sync wrapper can block forever once the
driver prints "USB camera marked dead"; the call therefore runs in a
FrameGrabber thread and a silent camera raises KinectStalled.

Untested on hardware: the adapter is tested against a fake module that
follows the documented Python binding.
"""

from __future__ import annotations

import importlib
import logging
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

from core.records import DepthFrame, Intrinsics, frozen_array
from drivers.kinect.errors import KinectError, KinectStalled, KinectUnavailable
from drivers.kinect.grabber import FrameGrabber, GrabbedFrames, call_with_timeout
from drivers.kinect.source import DEFAULT_STALL_S, KINECT_V1_INTRINSICS, KinectSource

log = logging.getLogger(__name__)

INSTALL_HINT = ("install libfreenect's Python binding: pip install freenect needs libfreenect-dev "
                "(Debian/Ubuntu: sudo apt install libfreenect-dev, then pip install 'slamdesk[freenect]'); "
                "on Windows build libfreenect with its Python wrapper and a libusb driver (Zadig)")
NO_DEVICE_HINT = ("libfreenect found no Kinect: check the USB cable and the Kinect's own power supply; "
                  "on Linux add the udev rules (or run with permission to the USB device), "
                  "on Windows install the libusb driver with Zadig")


class FreenectSource(GrabbedFrames, KinectSource):
    name = "freenect"

    def __init__(self, index: int = 0, intrinsics: Intrinsics = KINECT_V1_INTRINSICS,
                 stall_s: float = DEFAULT_STALL_S, first_frame_s: float = 5.0,
                 library: ModuleType | Any | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__()
        self._index = index
        self._intrinsics = intrinsics
        self._stall_s = stall_s
        self._first_frame_s = first_frame_s
        self._library = library  # a fake in tests; imported lazily otherwise
        self._clock = clock
        self._lib: Any = None
        self._grabber: FrameGrabber | None = None
        self._pending: DepthFrame | None = None  # the first frame, grabbed by open() to prove the camera works

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def has_player_index(self) -> bool:
        return False

    def _open(self) -> None:
        self._lib = self._library if self._library is not None else _import_freenect()
        if not hasattr(self._lib, "sync_get_depth") or not hasattr(self._lib, "DEPTH_MM"):
            raise KinectUnavailable(f"freenect: this binding has no sync_get_depth/DEPTH_MM; {INSTALL_HINT}")
        grabber = FrameGrabber(self._grab, self.name, self._stall_s, self._first_frame_s, self._clock)
        grabber.start()
        self._grabber = grabber
        try:
            first = grabber.next_frame(self._first_frame_s)
        except KinectStalled as error:
            self._shutdown()
            raise KinectUnavailable(f"freenect: {NO_DEVICE_HINT} ({error})") from error
        except KinectError as error:
            self._shutdown()
            raise KinectUnavailable(str(error)) from error
        log.info("freenect: first frame %dx%d", first.depth_mm.shape[1], first.depth_mm.shape[0])
        self._pending = first

    def _close(self) -> None:
        self._shutdown()

    def _shutdown(self) -> None:
        grabber, self._grabber = self._grabber, None
        if grabber is None:
            return
        if grabber.stop():
            call_with_timeout(getattr(self._lib, "sync_stop", None), 1.0, self.name)
        # else: the grabbing thread is stuck inside libfreenect; sync_stop would block on the same lock.

    def _grab(self) -> DepthFrame | None:
        result = self._lib.sync_get_depth(self._index, format=self._lib.DEPTH_MM)
        if result is None:  # the binding's way of saying "no device" or "transfer failed"
            return None
        depth, _device_ticks = result  # a device counter, not seconds: stamp with the host clock instead
        depth = np.asarray(depth)
        expected = (self._intrinsics.height_px, self._intrinsics.width_px)
        if depth.shape != expected:
            raise ValueError(f"depth image is {depth.shape}, expected {expected}")
        return DepthFrame(self._clock(), frozen_array(depth.astype(np.uint16, copy=True)), None)


def _import_freenect() -> ModuleType:
    try:
        return importlib.import_module("freenect")
    except ImportError as error:
        raise KinectUnavailable(f"freenect: the Python module 'freenect' is missing; {INSTALL_HINT}") from error

