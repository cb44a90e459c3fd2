"""The one interface every depth camera implements: simulator, replay, libfreenect and OpenNI2.

A source has a lifecycle (`open`/`close`, or a `with` block), delivers
immutable `DepthFrame` records through `read()` or the `frames()` iterator,
and states its intrinsics and whether it marks people with a player index.
Subclasses implement `_open`, `_close` and `_read`; the base class keeps the
lifecycle checks in one place.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Iterator
from types import TracebackType

from core.records import DepthFrame, Intrinsics
from drivers.kinect.errors import EndOfStream, KinectError

log = logging.getLogger(__name__)

# Kinect v1 depth at 640x480: the SDK's nominal focal length of about 571 px (58.5 x 45.6 deg).
# Hardware backends use it unless given a calibration.
KINECT_V1_INTRINSICS = Intrinsics(640, 480, 571.0, 571.0, 319.5, 239.5)
DEFAULT_STALL_S = 0.5  # no frame for this long is a stalled camera: 15 frames at 30 fps, well inside 1 s


class KinectSource(ABC):
    """A depth camera. Not thread-safe: one thread opens, reads and closes it."""

    name: str = "kinect"

    def __init__(self) -> None:
        self._is_open = False

    @property
    @abstractmethod
    def intrinsics(self) -> Intrinsics: ...

    @property
    @abstractmethod
    def has_player_index(self) -> bool:
        """Whether frames carry a player index (the Kinect SDK, NiTE2, the simulator); if not, segment people."""

    @property
    def is_open(self) -> bool:
        return self._is_open

    def open(self) -> KinectSource:
        if self._is_open:
            raise KinectError(f"{self.name}: already open")
        self._open()
        self._is_open = True
        log.info("%s: open (player index: %s)", self.name, "yes" if self.has_player_index else "no")
        return self

    def close(self) -> None:
        """Release the camera; safe to call twice and after a failure."""
        if not self._is_open:
            return
        self._is_open = False
        try:
            self._close()
        finally:
            log.info("%s: closed", self.name)

    def read(self, timeout_s: float | None = None) -> DepthFrame:
        """The next frame; KinectStalled if none comes within `timeout_s` (the source's default if None)."""
        if not self._is_open:
            raise KinectError(f"{self.name}: read from a source that is not open")
        return self._read(timeout_s)

    def frames(self, timeout_s: float | None = None) -> Iterator[DepthFrame]:
        """Frames until the source ends (a replay) or is closed; a stalled camera raises KinectStalled."""
        while self._is_open:
            try:
                yield self.read(timeout_s)
            except EndOfStream:
                return

    def __enter__(self) -> KinectSource:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @abstractmethod
    def _open(self) -> None: ...

    @abstractmethod
    def _close(self) -> None: ...

    @abstractmethod
    def _read(self, timeout_s: float | None) -> DepthFrame: ...
