"""The simulated Kinect behind the source interface, and hiding the player index to exercise segmentation."""

from __future__ import annotations

from collections.abc import Callable

from core.records import DepthFrame, Intrinsics, Pose2D
from drivers.kinect.source import KinectSource
from drivers.sim.kinect import SimKinect

# (simulated time in seconds, robot pose in the world): where and when the next frame is taken.
PoseProvider = Callable[[], tuple[float, Pose2D]]


def strip_player_index(frame: DepthFrame) -> DepthFrame:
    """The same frame as a camera without people tracking delivers it (libfreenect, OpenNI2 without NiTE2)."""
    return frame if frame.player_index is None else DepthFrame(frame.stamp_s, frame.depth_mm, None)


class SimKinectSource(KinectSource):
    """Renders a frame of the simulated world at the pose and time the provider gives, on each read.

    `hide_player_index` drops the simulator's player index, so the rest of the
    app must find people by segmentation (while tests keep the index as truth).
    """

    name = "sim"

    def __init__(self, kinect: SimKinect, pose_at: PoseProvider, hide_player_index: bool = False) -> None:
        super().__init__()
        self._kinect = kinect
        self._pose_at = pose_at
        self._hide = hide_player_index

    @property
    def intrinsics(self) -> Intrinsics:
        return self._kinect.intrinsics

    @property
    def has_player_index(self) -> bool:
        return not self._hide

    def _open(self) -> None:
        pass  # nothing to acquire: the world is already loaded

    def _close(self) -> None:
        pass

    def _read(self, timeout_s: float | None) -> DepthFrame:
        time_s, pose = self._pose_at()
        raw, _ = self._kinect.render(pose, time_s)
        frame = DepthFrame.from_sdk(time_s, raw)
        return strip_player_index(frame) if self._hide else frame
