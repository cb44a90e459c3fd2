"""Any source behind a stall watchdog: its reads run on a thread, a silent source raises KinectStalled.

The hardware backends have this built in; wrap other sources (a replay read
from a network share, a third-party camera) to get the same guarantee: a
source that stops delivering raises a clear error within `stall_s` instead of
hanging the worker.
"""

from __future__ import annotations

from core.records import DepthFrame, Intrinsics
from drivers.kinect.grabber import FrameGrabber
from drivers.kinect.source import DEFAULT_STALL_S, KinectSource


class StallWatchdog(KinectSource):
    def __init__(self, inner: KinectSource, stall_s: float = DEFAULT_STALL_S,
                 first_frame_s: float | None = None) -> None:
        super().__init__()
        self.name = f"{inner.name} (watched)"
        self._inner = inner
        self._stall_s = stall_s
        self._first_frame_s = first_frame_s
        self._grabber: FrameGrabber | None = None

    @property
    def intrinsics(self) -> Intrinsics:
        return self._inner.intrinsics

    @property
    def has_player_index(self) -> bool:
        return self._inner.has_player_index

    def _open(self) -> None:
        self._inner.open()
        # The inner read blocks for as long as it likes; the watchdog's deadline is what the caller sees.
        self._grabber = FrameGrabber(lambda: self._inner.read(None), self._inner.name, self._stall_s,
                                     self._first_frame_s, lockstep=True)
        self._grabber.start()

    def _close(self) -> None:
        grabber, self._grabber = self._grabber, None
        stopped = grabber.stop() if grabber is not None else True
        if stopped:
            self._inner.close()  # a thread stuck in the inner read keeps it; closing under it could crash

    def _read(self, timeout_s: float | None) -> DepthFrame:
        assert self._grabber is not None
        return self._grabber.next_frame(timeout_s)
