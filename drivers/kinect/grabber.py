"""A blocking camera call run in a daemon thread, so a hung driver cannot hang the caller.

libfreenect's `sync_get_depth` can block forever after "USB camera marked
dead", and OpenNI2's `read_frame` blocks until a frame comes. The grabber
calls such a function in a loop on its own thread and hands the newest frame
to the reader; the reader waits on a condition with a deadline and gets
KinectStalled when no new frame arrived in time. A thread stuck inside the
library is abandoned on close (it is a daemon, so it cannot keep the process
alive).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from core.records import DepthFrame
from drivers.kinect.errors import KinectError, KinectStalled

log = logging.getLogger(__name__)

Grab = Callable[[], DepthFrame | None]  # None: the library reported an error for this frame, try again
RETRY_S = 0.01  # pause after a failed grab, so an error loop does not spin the CPU


class FrameGrabber:
    """`lockstep=False` (a live camera) keeps only the newest frame; `lockstep=True` (a replay) hands out
    every frame, the thread waiting until the reader has taken the previous one."""

    def __init__(self, grab: Grab, name: str, stall_s: float, first_frame_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic, lockstep: bool = False) -> None:
        if stall_s <= 0:
            raise ValueError("stall_s must be positive")
        self._grab = grab
        self._name = name
        self._stall_s = stall_s
        self._first_frame_s = first_frame_s if first_frame_s is not None else stall_s
        self._clock = clock
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._latest: DepthFrame | None = None
        self._serial = 0  # frames grabbed so far
        self._taken = 0  # serial of the last frame handed out
        self._failure: BaseException | None = None
        self._failed_grabs = 0
        self._last_arrival = 0.0
        self._last_take = 0.0
        self._lockstep = lockstep
        self._thread: threading.Thread | None = None

    @property
    def failed_grabs(self) -> int:
        return self._failed_grabs

    def start(self) -> None:
        self._last_arrival = self._last_take = self._clock()
        self._thread = threading.Thread(target=self._loop, name=f"{self._name}-grabber", daemon=True)
        self._thread.start()

    def stop(self, join_s: float = 0.5) -> bool:
        """Ask the thread to end; True if it did within `join_s` (False: stuck in the library, abandoned)."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        thread = self._thread
        if thread is None:
            return True
        thread.join(join_s)
        if thread.is_alive():
            log.warning("%s: the camera thread is stuck in the driver; abandoning it", self._name)
            return False
        return True

    def next_frame(self, timeout_s: float | None = None) -> DepthFrame:
        """A frame newer than the last one returned, or KinectStalled once none has come for too long."""
        with self._cond:
            # The deadline runs from the last arrival, so a caller that reads late still learns of a stall
            # within stall_s of the camera going quiet (and a slow first frame gets first_frame_s).
            window = self._stall_s if self._serial else self._first_frame_s
            if timeout_s is not None:
                window = timeout_s
            deadline = max(self._last_arrival, self._last_take) + window
            while self._serial == self._taken:
                if isinstance(self._failure, KinectError):
                    raise self._failure  # already says what happened (a replay's end, a stall underneath)
                if self._failure is not None:
                    raise KinectError(f"{self._name}: {self._failure}") from self._failure
                remaining = deadline - self._clock()
                if remaining <= 0:
                    raise KinectStalled(
                        f"{self._name}: no depth frame for {window:.1f} s - camera unplugged or driver hung. "
                        "Check the USB cable and power, then reconnect.")
                self._cond.wait(remaining)
            assert self._latest is not None
            self._taken = self._serial
            self._last_take = self._clock()
            self._cond.notify_all()
            return self._latest

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                frame = self._grab()
            except BaseException as error:  # noqa: BLE001 - handed to the reader, who raises it
                with self._cond:
                    self._failure = error
                    self._cond.notify_all()
                return
            if frame is None:
                self._failed_grabs += 1
                self._stop.wait(RETRY_S)
                continue
            with self._cond:
                self._latest = frame
                self._serial += 1
                self._last_arrival = self._clock()
                self._cond.notify_all()
                while self._lockstep and self._taken != self._serial and not self._stop.is_set():
                    self._cond.wait()


def call_with_timeout(fn: Callable[[], object] | None, timeout_s: float, name: str) -> bool:
    """Call a driver's shutdown in a daemon thread: a dead camera must not hang the app on close.

    True if it returned in time (its exceptions are logged, not raised: closing goes on).
    """
    if fn is None:
        return True

    def run() -> None:
        try:
            fn()
        except Exception as error:  # noqa: BLE001 - a failing shutdown must not stop the rest of it
            log.warning("%s: %s", name, error)

    thread = threading.Thread(target=run, name=f"{name}-stop", daemon=True)
    thread.start()
    thread.join(timeout_s)
    if thread.is_alive():
        log.warning("%s: the driver did not stop within %.1f s; leaving it", name, timeout_s)
        return False
    return True


class GrabbedFrames:
    """The read path of a backend whose frames come from a FrameGrabber thread.

    open() grabs the first frame itself, to prove the camera works; read()
    hands that one out first, then the grabber's.
    """

    _pending: DepthFrame | None
    _grabber: FrameGrabber | None

    def _read(self, timeout_s: float | None) -> DepthFrame:
        pending, self._pending = self._pending, None
        if pending is not None:
            return pending
        assert self._grabber is not None
        return self._grabber.next_frame(timeout_s)
