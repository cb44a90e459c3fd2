"""Recorded frames behind the source interface: the session replay hands its depth frames to this."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from core.records import DepthFrame, Intrinsics
from drivers.kinect.errors import EndOfStream
from drivers.kinect.sim import strip_player_index
from drivers.kinect.source import KinectSource


class ReplayKinectSource(KinectSource):
    """Frames from any iterable (a session reader, a list in a test), in order, then EndOfStream.

    `has_player_index` is what the recording says about its camera; frames
    without an index are passed on as they are, so segmentation can run on them.
    """

    name = "replay"

    def __init__(self, frames: Iterable[DepthFrame], intrinsics: Intrinsics, has_player_index: bool,
                 hide_player_index: bool = False) -> None:
        super().__init__()
        self._source = frames
        self._intrinsics = intrinsics
        self._has_index = has_player_index and not hide_player_index
        self._hide = hide_player_index
        self._iterator: Iterator[DepthFrame] | None = None

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def has_player_index(self) -> bool:
        return self._has_index

    def _open(self) -> None:
        self._iterator = iter(self._source)

    def _close(self) -> None:
        self._iterator = None

    def _read(self, timeout_s: float | None) -> DepthFrame:
        assert self._iterator is not None
        try:
            frame = next(self._iterator)
        except StopIteration:
            raise EndOfStream(f"{self.name}: end of the recording") from None
        shape = (self._intrinsics.height_px, self._intrinsics.width_px)
        if frame.depth_mm.shape != shape:
            raise ValueError(f"{self.name}: frame at {frame.stamp_s:.3f} s is {frame.depth_mm.shape}, expected {shape}")
        return strip_player_index(frame) if self._hide else frame
