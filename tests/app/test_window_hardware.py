"""The hardware source in the window: a camera that stalls stops the robot; a missing library says what to install."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from app.window.connect_dialog import ConnectChoice
from app.window.hardware_source import LASER_NAMES, HardwareSource, laser_for
from core.params import SlamParams
from core.records import OdomDelta
from core.scan_merge import SOURCE_LASER
from drivers.kinect.freenect_source import FreenectSource
from drivers.laser import LaserUnavailable
from drivers.laser.sim_rplidar import SimRplidarServer
from drivers.laser.sim_urg import SimUrgServer
from drivers.sim.world import World, compile_world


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
        self.closed = False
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
        self.closed = True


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


# --- the laser on hardware: the simulated URG and RPLIDAR on socket:// URLs -----------------------------


def _room() -> World:
    room = [[-2.0, -1.5], [3.0, -1.5], [3.0, 1.5], [-2.0, 1.5], [-2.0, -1.5]]
    return compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": room}]}, "room")


@pytest.fixture
def urg_server() -> Iterator[SimUrgServer]:
    server = SimUrgServer(_room(), rng=np.random.default_rng(1)).start()
    yield server
    server.close()


def _camera() -> FreenectSource:
    return FreenectSource(library=HangingFreenect(good=1_000_000), stall_s=0.5)


@pytest.mark.parametrize("model", ["urg", "rplidar"])
def test_the_hardware_source_opens_the_chosen_laser_and_hands_its_scans_on(model: str) -> None:
    server = (SimUrgServer if model == "urg" else SimRplidarServer)(_room(), rng=np.random.default_rng(1)).start()
    robot = CountingRobot()
    try:
        source = HardwareSource("COM9", _camera(), robot=robot, laser=laser_for(model, server.url),
                                laser_name=LASER_NAMES[model])
        try:
            assert LASER_NAMES[model] in source.info().name and server.url in source.info().name
            deadline = time.monotonic() + 10.0
            scans = []
            while len(scans) < 3 and time.monotonic() < deadline:
                tick = source.tick(0.1, 0.0)
                if tick.laser is not None:
                    scans.append(tick.laser)
            assert len(scans) == 3
            assert all(np.isfinite(s.ranges_m).sum() > 100 for s in scans)
        finally:
            source.close()
        assert robot.stops >= 1
    finally:
        server.close()


def test_a_missing_laser_fails_the_connection_with_a_clear_message_and_stops_the_robot() -> None:
    robot = CountingRobot()
    with pytest.raises(LaserUnavailable, match=r"Hokuyo URG on socket://127\.0\.0\.1:9.*port, cable and power"):
        HardwareSource("COM9", _camera(), robot=robot, laser=laser_for("urg", "socket://127.0.0.1:9"),
                       laser_name="Hokuyo URG")
    assert robot.stops == 1 and robot.closed
    with pytest.raises(LaserUnavailable, match="no port chosen"):
        laser_for("rplidar", " ")


def test_an_unplugged_laser_stops_the_robot_and_says_so(qtbot, make_window, urg_server) -> None:  # type: ignore[no-untyped-def]
    robot = CountingRobot()

    def sources(choice: ConnectChoice):  # type: ignore[no-untyped-def]
        return lambda: HardwareSource(choice.port, _camera(), robot=robot,
                                      laser=laser_for(choice.laser, choice.laser_port), laser_name="Hokuyo URG")

    window = make_window(sources=sources, connect=False)
    window.params.apply(SlamParams().with_value("frontend.backend", "hector").with_value("frontend.scan", "merged"))
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        assert window.connect_source(ConnectChoice("hardware", port="COM9", laser="urg", laser_port=urg_server.url))
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.result.scan_source is not None
                    and SOURCE_LASER in set(np.asarray(window.model.latest.result.scan_source).tolist()),
                    timeout=10_000)  # the merged scan carries the laser's beams
    stops = robot.stops
    with qtbot.waitSignal(window.session.failed, timeout=10_000) as blocker:
        urg_server.unplug()
    assert "Hokuyo URG" in str(blocker.args[0]) and "lost" in str(blocker.args[0])
    qtbot.waitUntil(lambda: robot.stops > stops, timeout=2_000)
