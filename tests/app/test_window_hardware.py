"""The hardware source in the window: a camera that stalls stops the robot; a missing library says what to install."""

from __future__ import annotations

import threading

import numpy as np

from app.window.connect_dialog import ConnectChoice
from app.window.hardware_source import HardwareSource
from core.records import OdomDelta
from drivers.kinect.freenect_source import FreenectSource


class HangingFreenect:
    """libfreenect's documented sync API; after `good` frames the call hangs ("USB camera marked dead")."""

    DEPTH_MM = 5

    def __init__(self, good: int) -> None:
        self.good = good
        self.calls = 0
        self.release = threading.Event()

    def sync_get_depth(self, index: int = 0, format: int = 0):  # noqa: A002 - the library's own name
        self.calls += 1
        if self.calls > self.good:
            self.release.wait()
            return None
        return np.full((480, 640), 2000, dtype=np.uint16), self.calls

    def sync_stop(self) -> None:
        self.release.set()


class CountingRobot:
    def __init__(self) -> None:
        self.stops = 0
        self.commands: list[tuple[float, float]] = []

    def drive(self, v_mps: float, omega_radps: float) -> bool:
        self.commands.append((v_mps, omega_radps))
        return True

    def stop(self) -> bool:
        self.stops += 1
        return True

    def take_odometry(self) -> OdomDelta:
        return OdomDelta(0.0, 0.0, 0.0, 0.0)

    def close(self) -> None:
        pass


def test_a_stalled_camera_is_reported_and_the_robot_stops(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    library = HangingFreenect(good=5)
    robot = CountingRobot()
    kinect = FreenectSource(library=library, stall_s=0.5)
    window = make_window(sources=lambda choice: (lambda: HardwareSource(choice.port, kinect, robot=robot)),
                         connect=False)
    try:
        with qtbot.waitSignal(window.session.failed, timeout=5_000) as blocker:
            assert window.connect_source(ConnectChoice("hardware", port="COM9"))
        assert "stall" in str(blocker.args[0]).lower() or "no frame" in str(blocker.args[0]).lower()
        qtbot.waitUntil(lambda: robot.stops >= 1, timeout=2_000)
        assert window.banner.isVisible()
    finally:
        library.release.set()


def test_a_missing_kinect_library_says_what_to_install(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    with qtbot.waitSignal(window.session.failed, timeout=5_000) as blocker:
        window.connect_source(ConnectChoice("hardware", port="socket://127.0.0.1:9", kinect="freenect"))
    assert "install" in str(blocker.args[0]).lower()
