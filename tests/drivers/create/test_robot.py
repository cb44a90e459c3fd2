"""CreateRobot end to end over socket:// against the simulated Create, and its faults."""

import math
import socket
import threading

import numpy as np
import pytest

from drivers.create import CreateRobot, LinkState, OIMode, RobotEvent
from drivers.create.odometry import CREATE2_M_PER_COUNT
from drivers.create.status import (
    EVENT_CONNECTED,
    EVENT_DEAD_MAN_STOP,
    EVENT_LINK_LOST,
    EVENT_SAFETY_STOP,
)
from drivers.sim.create_server import SimCreateServer
from drivers.sim.kinematics import OdometryErrorProfile
from drivers.sim.world import compile_world

ROOM = [[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0], [-3.0, -3.0]]
FAST = {"reconnect_backoff_s": (0.02, 0.1)}


def world(**extra: object):
    return compile_world({"start": {"x_m": 0.0, "y_m": 0.0}, "wall": [{"points": ROOM}], **extra})


class Events:
    """Collects robot events; wait() blocks on a threading.Event per kind."""

    def __init__(self) -> None:
        self.seen: list[RobotEvent] = []
        self._flags: dict[str, threading.Event] = {}
        self._lock = threading.Lock()

    def __call__(self, event: RobotEvent) -> None:
        with self._lock:
            self.seen.append(event)
            self._flag(event.kind).set()

    def _flag(self, kind: str) -> threading.Event:
        return self._flags.setdefault(kind, threading.Event())

    def wait(self, kind: str, timeout_s: float = 3.0) -> bool:
        with self._lock:
            flag = self._flag(kind)
        return flag.wait(timeout_s)

    def count(self, kind: str) -> int:
        with self._lock:
            return sum(e.kind == kind for e in self.seen)


def server_for(model: str, **kw: object) -> SimCreateServer:
    kw.setdefault("world", world())
    kw.setdefault("profile", OdometryErrorProfile.perfect())
    return SimCreateServer(model=model, rng=np.random.default_rng(3), **kw)


def wait_for_stop(server: SimCreateServer, robot: CreateRobot) -> None:
    assert server.wait_for_commands(robot.commands_sent, 2.0)


@pytest.mark.parametrize(("model", "yaw_tol_deg"), [("create2", 0.5), ("create1", 4.0)])
def test_forward_1m_and_turn_90deg_match_the_noise_free_truth(model: str, yaw_tol_deg: float) -> None:
    with server_for(model) as server, CreateRobot(server.url, model) as robot:
        moved = robot.forward(1.0, 0.5)
        pose = server.body.pose
        assert pose.x_m == pytest.approx(1.0, abs=0.01)
        assert moved.dx_m == pytest.approx(pose.x_m, abs=0.002)   # encoder / mm quantisation
        turned = robot.rotate(math.pi / 2, 1.5)
        true_turn = server.body.pose.yaw_rad - pose.yaw_rad
        assert math.degrees(true_turn) == pytest.approx(90.0, abs=3.0)
        # Create 1: each angle read drops up to a degree (the firmware's remainder loss).
        assert math.degrees(turned.dyaw_rad) == pytest.approx(math.degrees(true_turn), abs=yaw_tol_deg)
        total = robot.take_odometry()
        assert total.dx_m == pytest.approx(1.0, abs=0.01)
        assert total.dyaw_rad == pytest.approx(true_turn, abs=0.07)
        assert server.wheel_speeds_mps == (0.0, 0.0)


def test_create2_odometry_follows_the_error_model() -> None:
    with server_for("create2", profile=OdometryErrorProfile()) as server, \
            CreateRobot(server.url, "create2") as robot:
        turned = robot.rotate(math.pi / 2, 1.5)
        body = server.body
        model_turn = (body.measured_right_m - body.measured_left_m) / body.wheelbase_m
        true_turn = body.pose.yaw_rad
        # What the encoders say, not the truth: a turn in place reads about 25 % long.
        quantum_rad = 2 * CREATE2_M_PER_COUNT / body.wheelbase_m
        assert turned.dyaw_rad == pytest.approx(model_turn, abs=quantum_rad + 1e-3)
        assert turned.dyaw_rad / true_turn == pytest.approx(1.25, abs=0.05)


@pytest.mark.parametrize(("start", "distance_m"), [(65500, 0.1), (30, -0.1)])
def test_encoder_wrap_in_both_directions(start: int, distance_m: float) -> None:
    with server_for("create2", initial_encoder_counts=(start, start)) as server, \
            CreateRobot(server.url, "create2") as robot:
        moved = robot.forward(distance_m, 0.2)
        assert moved.dx_m == pytest.approx(server.body.pose.x_m, abs=0.002)
        assert moved.dx_m == pytest.approx(distance_m, abs=0.01)
        left, _ = server.encoder_counts
        assert (left < start) == (distance_m > 0)  # it really rolled over


def test_dead_man_stops_the_robot() -> None:
    events = Events()
    with server_for("create2") as server, CreateRobot(server.url, "create2", dead_man_s=0.1) as robot:
        robot.add_listener(events)
        assert robot.drive(0.2, 0.0)
        assert events.wait(EVENT_DEAD_MAN_STOP)
        wait_for_stop(server, robot)
        assert server.wheel_speeds_mps == (0.0, 0.0)
        assert events.count(EVENT_DEAD_MAN_STOP) == 1


def test_bump_stops_the_robot_and_blocks_forward_motion() -> None:
    events = Events()
    wall = world(box=[{"center": [0.5, 0.0], "size_m": [0.1, 2.0], "height_m": 0.3}])
    with server_for("create2", world=wall) as server, \
            CreateRobot(server.url, "create2", dead_man_s=5.0) as robot:
        robot.add_listener(events)
        robot.drive(0.3, 0.0)
        assert events.wait(EVENT_SAFETY_STOP)
        wait_for_stop(server, robot)
        assert server.wheel_speeds_mps == (0.0, 0.0)
        assert "bump" in events.seen[-1].message
        assert server.body.pose.x_m < 0.5 - 0.05 - 0.17 + 0.01
        assert robot.drive(-0.1, 0.0)  # backing away is allowed


def test_override_lets_the_robot_push_on_a_bump() -> None:
    wall = world(box=[{"center": [0.5, 0.0], "size_m": [0.1, 2.0], "height_m": 0.3}])
    events = Events()
    with server_for("create2", world=wall) as server, \
            CreateRobot(server.url, "create2", dead_man_s=5.0, override_safety=True) as robot:
        robot.add_listener(events)
        robot.drive(0.3, 0.0)
        # Wait until the bumper has been seen pressed for a while, then check nobody stopped.
        seen = robot.frames_received
        while not robot.status().hazards.bump:
            assert robot.wait_for_frames(seen + 1, 2.0)
            seen += 1
        assert robot.wait_for_frames(seen + 10, 2.0)
        assert server.wheel_speeds_mps == (0.3, 0.3)
        assert events.count(EVENT_SAFETY_STOP) == 0


def test_cliff_stops_the_robot_and_is_reported() -> None:
    events = Events()
    cliffy = world(cliff=[{"min": [0.3, -1.0], "max": [1.0, 1.0]}])
    with server_for("create1", world=cliffy) as server, \
            CreateRobot(server.url, "create1", dead_man_s=5.0) as robot:
        robot.add_listener(events)
        robot.drive(0.3, 0.0)
        assert events.wait(EVENT_SAFETY_STOP)
        wait_for_stop(server, robot)
        status = robot.status()
        assert status.hazards.cliff and server.wheel_speeds_mps == (0.0, 0.0)
        assert server.mode in (OIMode.PASSIVE, OIMode.SAFE)


def test_unplug_mid_stream_reports_stops_and_reconnects() -> None:
    events = Events()
    with server_for("create2") as server, \
            CreateRobot(server.url, "create2", dead_man_s=None, **FAST) as robot:
        robot.add_listener(events)
        robot.drive(0.2, 0.0)
        wait_for_stop(server, robot)
        server.unplug()
        assert events.wait(EVENT_LINK_LOST)
        status = robot.status()
        assert status.link is LinkState.RECONNECTING
        assert status.last_error is not None and "lost" in status.last_error
        assert robot.drive(0.2, 0.0) is False  # nothing to send it on
        # The robot kept driving while unplugged (a cut cable cannot stop it) ...
        assert server.wheel_speeds_mps == (0.2, 0.2)
        connected = events.count(EVENT_CONNECTED)
        server.replug()
        assert server.wait_for_connection(2, 3.0)
        assert robot.wait_for_frames(robot.frames_received + 5, 3.0)
        # ... and the reconnect stops it first thing.
        assert robot.status().link is LinkState.CONNECTED
        assert events.count(EVENT_CONNECTED) == connected + 1
        assert server.wheel_speeds_mps == (0.0, 0.0)
        assert server.mode is OIMode.SAFE


def test_close_stops_and_leaves_passive() -> None:
    with server_for("create2") as server:
        robot = CreateRobot(server.url, "create2").open()
        robot.drive(0.1, 0.2)
        robot.close()
        assert server.wait_for_commands(robot.commands_sent, 2.0)
        assert server.mode is OIMode.PASSIVE and server.wheel_speeds_mps == (0.0, 0.0)
        assert robot.status().link is LinkState.CLOSED
        with pytest.raises(RuntimeError):
            robot.drive(0.1, 0.0)


def test_garbage_and_text_in_the_stream_are_survived() -> None:
    with server_for("create2") as server, CreateRobot(server.url, "create2") as robot:
        rng = np.random.default_rng(7)
        for _ in range(5):
            noise = rng.integers(0, 256, 40, dtype=np.uint8).tobytes()
            server.inject(noise + b"battery-current-zero 258\r\n")
        start = robot.frames_received
        assert robot.wait_for_frames(start + 20, 3.0)
        assert robot.status().oi_mode is OIMode.SAFE


def test_open_errors_are_clear() -> None:
    with pytest.raises(ConnectionError, match="cannot open"):
        CreateRobot("socket://127.0.0.1:1", "create2").open()
    # Something listens but never speaks OI (a wrong port, a robot that is off).
    with socket.create_server(("127.0.0.1", 0)) as mute:
        url = f"socket://127.0.0.1:{mute.getsockname()[1]}"
        with pytest.raises(TimeoutError, match="no sensor data"):
            CreateRobot(url, "create1").open(timeout_s=0.3)
    with pytest.raises(ValueError, match="unknown robot model"):
        CreateRobot("loop://", "roomba")


def test_lockstep_is_deterministic() -> None:
    def run() -> tuple[float, float, float]:
        rng = np.random.default_rng(5)
        with SimCreateServer(world=world(), model="create2", clock="lockstep", rng=rng) as server:
            robot = CreateRobot(server.url, "create2", dead_man_s=None, data_timeout_s=None,
                                stamp_source="frames")
            robot.open(timeout_s=None)
            try:
                robot.drive(0.3, 0.4)
                for step in range(1, 41):
                    assert server.wait_for_commands(robot.commands_sent, 2.0)
                    server.advance(0.015)
                    assert robot.wait_for_frames(step, 2.0)
                odo = robot.take_odometry()
                assert odo.stamp_s == pytest.approx(40 * 0.015)
                return odo.dx_m, odo.dy_m, odo.dyaw_rad
            finally:
                robot.close()

    first, second = run(), run()
    assert first == second and first[0] > 0.1
