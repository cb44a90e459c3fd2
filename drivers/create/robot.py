"""CreateRobot: drive an iRobot Create over the Open Interface and read its odometry.

Lifecycle: CreateRobot(port, model) -> open() (or `with`) -> drive()/forward()/
rotate()/take_odometry()/status() -> close(). `port` is a device name (COM3,
/dev/ttyUSB0) or any pyserial URL (socket://127.0.0.1:PORT for the simulator).

Threads: a reader thread owns the serial port (reads the 15 ms stream, parses
frames, accumulates odometry, applies the safety rules, reconnects with
backoff after a serial error); a watchdog thread stops the robot when no
drive command arrived for `dead_man_s`. Listeners are plain callables called
on those threads: keep them short and thread-safe (a Qt signal emit is fine).

Lockstep simulation (SimCreateServer(clock="lockstep")): wall time is not sim
time there, so pass dead_man_s=None, data_timeout_s=None, stamp_source="frames"
and open(timeout_s=None). After wait_for_frames(n), call
server.wait_for_commands(robot.commands_sent, ...) before the next advance():
every command the reader sent in reaction to those frames (a safety stop, a
Create 1 odometry read) is counted before frames_received moves, so the run is
deterministic.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import time
from collections.abc import Callable, Mapping
from types import TracebackType

import serial

from core.records import OdomDelta
from drivers.create import codec
from drivers.create.codec import OIMode
from drivers.create.models import STREAM_PERIOD_S, RobotModel, robot_model
from drivers.create.odometry import EncoderOdometry, OdometryAccumulator, distance_angle_delta
from drivers.create.parser import StreamFrame, StreamParser
from drivers.create.status import (
    EVENT_BLOCKED,
    EVENT_CONNECTED,
    EVENT_DEAD_MAN_STOP,
    EVENT_LINK_LOST,
    EVENT_MODE_CHANGED,
    EVENT_SAFETY_STOP,
    Battery,
    Hazards,
    LinkState,
    RobotEvent,
    RobotStatus,
)

log = logging.getLogger(__name__)

Listener = Callable[[RobotEvent], None]
# pyserial raises SerialException (an OSError), and TypeError / AttributeError from a port closed under it.
_SERIAL_ERRORS: tuple[type[BaseException], ...] = (
    serial.SerialException, OSError, ValueError, TypeError, AttributeError)

# Create 1 angle reads lose up to 1 degree each, so read 19/20 only after about
# this much predicted turn, at least this often while moving, and once after a stop.
CREATE1_READ_TURN_RAD = math.radians(45.0)
CREATE1_READ_MAX_FRAMES = 66      # about 1 s while moving
CREATE1_READ_IDLE_FRAMES = 333    # about 5 s at rest
CREATE1_READ_AFTER_STOP_FRAMES = 2
MAX_PLAUSIBLE_SPEED_MPS = 0.6


class CreateRobot:
    def __init__(self, port: str, model: str = "create2", *, dead_man_s: float | None = 0.5,
                 override_safety: bool = False, baud: int | None = None,
                 reconnect_backoff_s: tuple[float, float] = (0.25, 4.0),
                 data_timeout_s: float | None = 1.0, stamp_source: str = "monotonic",
                 header_in_checksum: bool = True) -> None:
        if dead_man_s is not None and not dead_man_s > 0:
            raise ValueError(f"dead_man_s must be positive or None, got {dead_man_s}")
        if stamp_source not in ("monotonic", "frames"):
            raise ValueError(f"stamp_source must be 'monotonic' or 'frames', got {stamp_source!r}")
        self.port = port
        self.model: RobotModel = robot_model(model)
        self.baud = baud or self.model.baud
        self.dead_man_s = dead_man_s
        self.override_safety = override_safety
        self.reconnect_backoff_s = reconnect_backoff_s
        self.data_timeout_s = data_timeout_s
        self.stamp_source = stamp_source
        self._lock = threading.RLock()
        self._frame_cond = threading.Condition(self._lock)
        self._write_lock = threading.Lock()
        self._closing = threading.Event()
        self._threads: list[threading.Thread] = []
        self._serial: serial.SerialBase | None = None
        self._parser = StreamParser([self.model.stream_packets, self.model.stream_with_odometry],
                                    header_in_checksum=header_in_checksum)
        self._encoders = EncoderOdometry(self.model.wheelbase_m)
        self._odometry = OdometryAccumulator()
        self._maneuver: OdometryAccumulator | None = None
        self._listeners: list[Listener] = []
        self._link = LinkState.CLOSED
        self._hazards = Hazards()
        self._battery = Battery()
        self._mode: OIMode | None = None
        self._last_error: str | None = None
        self._command_mm_s = (0, 0)
        self._last_drive_s = time.monotonic()
        self._last_data_s = time.monotonic()
        self._last_frame_s = 0.0
        self._last_frame_stamp_s = 0.0
        self._safety_stops = 0
        self.frames_received = 0
        self.commands_sent = 0
        # Create 1 odometry read scheduling (see CREATE1_READ_*).
        self._c1_pending_turn_rad = 0.0
        self._c1_pending_m = 0.0
        self._c1_frames_since_read = 0
        self._c1_read_requested = False
        self._c1_discard_read = True
        self._c1_stop_countdown: int | None = None
        # Measured / commanded ratios seen at past reads: the floor's scrub and the wheel scale.
        self._c1_turn_gain = 1.0
        self._c1_distance_gain = 1.0

    # --- lifecycle -------------------------------------------------------

    def open(self, timeout_s: float | None = 2.0) -> CreateRobot:
        """Connect, enter Safe mode, start the stream; wait for the first frame unless timeout_s is None."""
        with self._lock:
            if self._link is not LinkState.CLOSED:
                raise RuntimeError("CreateRobot is already open")
            self._link = LinkState.CONNECTING
            self._closing.clear()
        try:
            self._connect()
        except _SERIAL_ERRORS as error:
            with self._lock:
                self._link = LinkState.CLOSED
            raise ConnectionError(f"cannot open {self.port}: {error}") from error
        self._spawn(self._reader_loop, "create-reader")
        self._spawn(self._watchdog_loop, "create-watchdog")
        if timeout_s is not None and not self.wait_for_frames(1, timeout_s):
            self.close()
            raise TimeoutError(f"no sensor data from {self.port} within {timeout_s:g} s "
                               f"(is the robot on, and is it a {self.model.name} at {self.baud} baud?)")
        return self

    def close(self) -> None:
        """Stop the robot, leave it in Passive and release the port."""
        with self._lock:
            if self._link is LinkState.CLOSED:
                return
            self._command_mm_s = (0, 0)
        self._write(codec.drive_direct(left_mm_s=0, right_mm_s=0))
        self._write(codec.pause_resume_stream(False))
        self._write(codec.start())  # Start puts the OI in Passive, where it sleeps when idle
        self._closing.set()
        with self._frame_cond:
            self._frame_cond.notify_all()
        for thread in self._threads:
            if thread is not threading.current_thread():
                thread.join(timeout=2.0)
        self._threads.clear()
        with self._write_lock:
            port, self._serial = self._serial, None
        if port is not None:
            with contextlib.suppress(*_SERIAL_ERRORS):
                port.flush()
            port.close()
        with self._lock:
            self._link = LinkState.CLOSED
        log.info("closed %s", self.port)

    def __enter__(self) -> CreateRobot:
        if self._link is LinkState.CLOSED:
            self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def add_listener(self, listener: Listener) -> None:
        self._listeners.append(listener)

    # --- commands --------------------------------------------------------

    def drive(self, v_mps: float, omega_radps: float) -> bool:
        """Command a body twist (m/s, rad/s, counter-clockwise positive); refreshes the dead-man.

        Returns False when the command was not sent as asked: a hazard blocks
        the motion (the robot is stopped instead) or the link is down.
        """
        left, right = codec.wheel_speeds_mm_s(v_mps, omega_radps, self.model.wheelbase_m)
        return self._command(left, right)

    def stop(self) -> bool:
        return self._command(0, 0)

    def forward(self, distance_m: float, speed_mps: float = 0.2, timeout_s: float | None = None) -> OdomDelta:
        """Drive straight by distance_m (negative: backwards) by the measured odometry; returns it."""
        if not math.isfinite(distance_m) or not speed_mps > 0:
            raise ValueError(f"bad forward move: distance {distance_m} m at {speed_mps} m/s")
        v = math.copysign(speed_mps, distance_m)
        sign = math.copysign(1.0, distance_m)
        return self._maneuver_run(abs(distance_m), lambda: self.drive(v, 0.0),
                                  lambda acc, pending: sign * (acc.distance_m + pending[0]),
                                  abs(v), timeout_s or 3.0 * abs(distance_m) / speed_mps + 2.0)

    def rotate(self, angle_rad: float, omega_radps: float = 0.5, timeout_s: float | None = None) -> OdomDelta:
        """Turn in place by angle_rad (counter-clockwise positive) by the measured odometry; returns it."""
        if not math.isfinite(angle_rad) or not omega_radps > 0:
            raise ValueError(f"bad rotation: {angle_rad} rad at {omega_radps} rad/s")
        w = math.copysign(omega_radps, angle_rad)
        sign = math.copysign(1.0, angle_rad)
        return self._maneuver_run(abs(angle_rad), lambda: self.drive(0.0, w),
                                  lambda acc, pending: sign * (acc.total.dyaw_rad + pending[1]),
                                  abs(w), timeout_s or 3.0 * abs(angle_rad) / omega_radps + 2.0)

    # --- readings --------------------------------------------------------

    def take_odometry(self) -> OdomDelta:
        """All motion since the previous call, in the robot frame at that call; stamped at the last frame."""
        with self._lock:
            return self._odometry.take(self._last_frame_stamp_s)

    def status(self) -> RobotStatus:
        with self._lock:
            return RobotStatus(self._link, self.model.name, self._hazards, self._battery, self._mode,
                               self.frames_received, self._parser.corrupt_frames, self.override_safety,
                               self._last_error, self._last_frame_stamp_s)

    def wait_for_frames(self, count: int, timeout_s: float) -> bool:
        """Block until frames_received >= count (True) or timeout_s passes (False)."""
        with self._frame_cond:
            return self._frame_cond.wait_for(
                lambda: self.frames_received >= count or self._closing.is_set(), timeout_s
            ) and self.frames_received >= count

    @property
    def safety_stops(self) -> int:
        return self._safety_stops

    # --- internals: commands ----------------------------------------------

    def _command(self, left_mm_s: int, right_mm_s: int) -> bool:
        events: list[tuple[str, str]] = []
        with self._lock:
            if self._link is LinkState.CLOSED:
                raise RuntimeError("CreateRobot is not open")
            allowed = self._allows(left_mm_s, right_mm_s)
            if not allowed:
                events.append((EVENT_BLOCKED, f"motion blocked: {self._hazards.describe()}"))
                left_mm_s = right_mm_s = 0
            moving = (left_mm_s, right_mm_s) != (0, 0)
            if self._command_mm_s != (0, 0) and not moving:
                self._c1_stop_countdown = CREATE1_READ_AFTER_STOP_FRAMES
            # After a cliff or wheel drop the OI falls back to Passive; a deliberate command re-arms Safe.
            if moving and self._mode is OIMode.PASSIVE:
                self._write(codec.safe())
            self._command_mm_s = (left_mm_s, right_mm_s)
            self._last_drive_s = time.monotonic()
            sent = self._write(codec.drive_direct(left_mm_s=left_mm_s, right_mm_s=right_mm_s))
        self._emit(events)
        return sent and allowed

    def _allows(self, left_mm_s: int, right_mm_s: int) -> bool:
        if self.override_safety or (left_mm_s, right_mm_s) == (0, 0):
            return True
        hazards = self._hazards
        if hazards.wheel_drop:
            return False
        forward = left_mm_s + right_mm_s > 0
        # Backing away from a bump or a cliff, or turning in place, stays possible.
        return not ((hazards.bump or hazards.cliff) and forward)

    def _write(self, data: bytes) -> bool:
        """Send one OI command; False if there is no link (the reader thread handles reconnects)."""
        with self._write_lock:
            port = self._serial
            if port is None:
                return False
            try:
                port.write(data)
            except _SERIAL_ERRORS as error:
                log.warning("write to %s failed: %s", self.port, error)
                return False
            self.commands_sent += 1
            return True

    def _maneuver_run(self, goal: float, command: Callable[[], bool],
                      progress: Callable[[OdometryAccumulator, tuple[float, float]], float],
                      rate: float, timeout_s: float) -> OdomDelta:
        with self._lock:
            if self._maneuver is not None:
                raise RuntimeError("another forward/rotate is running")
            self._maneuver = OdometryAccumulator(self._last_frame_stamp_s)
            frames = self.frames_received
            stops = self._safety_stops
        deadline = time.monotonic() + timeout_s
        try:
            while True:
                if not command() and self._safety_stops != stops:
                    log.warning("move ended early: %s", self._hazards.describe())
                    break
                seen = frames

                def advanced(seen: int = seen) -> bool:
                    return (self.frames_received > seen or self._closing.is_set()
                            or self._link is not LinkState.CONNECTED)

                with self._frame_cond:
                    self._frame_cond.wait_for(advanced, 0.5)
                    link, frames = self._link, self.frames_received
                    pending = (self._c1_pending_m * self._c1_distance_gain,
                               self._c1_pending_turn_rad * self._c1_turn_gain)
                    done = progress(self._maneuver, pending)
                if link is not LinkState.CONNECTED:
                    raise ConnectionError(f"link to {self.port} lost during the move: {self._last_error}")
                if self._safety_stops != stops:
                    log.warning("move ended early: %s", self._hazards.describe())
                    break
                # Stop half a frame early: the robot covers about that much before the stop lands.
                if goal - done <= 0.5 * rate * STREAM_PERIOD_S:
                    break
                if time.monotonic() > deadline:
                    raise TimeoutError(f"move did not finish within {timeout_s:.1f} s")
            self.stop()
            self._settle(frames)
            with self._lock:
                return self._maneuver.total
        finally:
            if self._command_mm_s != (0, 0):
                self.stop()
            with self._lock:
                self._maneuver = None

    def _settle(self, frames: int) -> None:
        """Wait until the odometry after the stop has arrived (Create 1: the final 19/20 read)."""
        deadline = time.monotonic() + 2.0
        target = frames + 3
        while time.monotonic() < deadline:
            if not self.wait_for_frames(target, 0.5):
                return
            with self._lock:
                if self.model.odometry == "encoders" or (
                        self._c1_stop_countdown is None and not self._c1_read_requested
                        and self._c1_pending_turn_rad == 0.0 and self._c1_pending_m == 0.0):
                    return
            target += 1

    # --- internals: link -------------------------------------------------

    def _spawn(self, target: Callable[[], None], name: str) -> None:
        thread = threading.Thread(target=target, name=f"{name}[{self.port}]", daemon=True)
        thread.start()
        self._threads.append(thread)

    def _connect(self) -> None:
        port = serial.serial_for_url(self.port, baudrate=self.baud, timeout=0.01, write_timeout=0.5)
        self._parser.reset()
        with self._write_lock:
            self._serial = port
        with self._lock:
            self._last_data_s = time.monotonic()
            self._command_mm_s = (0, 0)
            self._handshake()
            self._link = LinkState.CONNECTED
        log.info("connected to %s (%s at %d baud)", self.port, self.model.name, self.baud)
        self._emit([(EVENT_CONNECTED, f"connected to {self.port}")])

    def _handshake(self) -> None:
        """Start (Passive), Safe, motors off, then the stream (Create 1: with one odometry read)."""
        self._write(codec.start())
        self._write(codec.safe())
        self._write(codec.drive_direct(left_mm_s=0, right_mm_s=0))
        if self.model.odometry == "encoders":
            self._write(codec.stream(self.model.stream_packets))
        else:
            # Read 19/20 once now: it clears what the robot accumulated while we were away.
            self._c1_read_requested = True
            self._write(codec.stream(self.model.stream_with_odometry))

    def _reader_loop(self) -> None:
        backoff_s = self.reconnect_backoff_s[0]
        while not self._closing.is_set():
            port = self._serial
            if port is None:
                if self._closing.wait(backoff_s):
                    break
                try:
                    self._connect()
                    backoff_s = self.reconnect_backoff_s[0]
                except _SERIAL_ERRORS as error:
                    backoff_s = min(2.0 * backoff_s, self.reconnect_backoff_s[1])
                    log.debug("reconnect to %s failed (%s); next try in %.2f s", self.port, error, backoff_s)
                continue
            try:
                data = port.read(4096)
            except _SERIAL_ERRORS as error:
                if self._closing.is_set():
                    break
                self._link_lost(error)
                continue
            if data:
                self._last_data_s = time.monotonic()
                for frame in self._parser.feed(data):
                    self._on_frame(frame)
            elif self.data_timeout_s is not None and (
                    time.monotonic() - self._last_data_s > self.data_timeout_s):
                self._on_silence()

    def _link_lost(self, error: BaseException) -> None:
        message = f"serial link to {self.port} lost: {error or type(error).__name__}"
        log.error("%s; stopping and reconnecting", message)
        self._write(codec.drive_direct(left_mm_s=0, right_mm_s=0))  # usually fails; try anyway
        with self._write_lock:
            port, self._serial = self._serial, None
        if port is not None:
            with contextlib.suppress(*_SERIAL_ERRORS):
                port.close()
        with self._frame_cond:
            self._command_mm_s = (0, 0)
            self._last_error = message
            self._link = LinkState.RECONNECTING
            self._frame_cond.notify_all()
        self._emit([(EVENT_LINK_LOST, message)])

    def _on_silence(self) -> None:
        """No data for data_timeout_s: like libcreate, send Start and restart the stream."""
        self._last_data_s = time.monotonic()
        with self._lock:
            self._last_error = (f"no sensor data from {self.port} for {self.data_timeout_s:g} s; "
                                "restarting the stream")
            log.warning(self._last_error)
            self._handshake()

    def _watchdog_loop(self) -> None:
        period_s = 0.05 if self.dead_man_s is None else min(0.05, self.dead_man_s / 5.0)
        while not self._closing.wait(period_s):
            if self.dead_man_s is None:
                continue
            with self._lock:
                idle_s = time.monotonic() - self._last_drive_s
                expired = self._command_mm_s != (0, 0) and idle_s > self.dead_man_s
                if expired:
                    self._command_mm_s = (0, 0)
                    self._c1_stop_countdown = CREATE1_READ_AFTER_STOP_FRAMES
                    self._write(codec.drive_direct(left_mm_s=0, right_mm_s=0))
            if expired:
                log.warning("dead-man: no drive command for %.2f s, robot stopped", idle_s)
                self._emit([(EVENT_DEAD_MAN_STOP, f"no drive command for {idle_s:.2f} s: stopped")])

    # --- internals: frames -----------------------------------------------

    def _stamp(self) -> float:
        if self.stamp_source == "frames":
            return (self.frames_received + 1) * STREAM_PERIOD_S
        return time.monotonic()

    def _on_frame(self, frame: StreamFrame) -> None:
        events: list[tuple[str, str]] = []
        stamp = self._stamp()
        with self._frame_cond:
            values = frame.values
            hazards = Hazards.from_packets(values)
            self._battery = Battery(values.get(22, 0), values.get(23, 0), values.get(25, 0),
                                    values.get(26, 0), values.get(21, 0))
            mode = OIMode(values[35]) if values.get(35, -1) in OIMode._value2member_map_ else None
            if mode is not self._mode and self._mode is not None:
                events.append((EVENT_MODE_CHANGED, f"OI mode {self._mode.name if self._mode else '?'} -> "
                                                   f"{mode.name if mode else '?'}"))
            self._mode = mode
            self._update_odometry(frame, stamp)
            if hazards != self._hazards and hazards.any:
                log.info("hazards: %s", hazards.describe())
            self._hazards = hazards
            left, right = self._command_mm_s
            if (left, right) != (0, 0) and not self._allows(left, right):
                self._command_mm_s = (0, 0)
                self._c1_stop_countdown = CREATE1_READ_AFTER_STOP_FRAMES
                self._write(codec.drive_direct(left_mm_s=0, right_mm_s=0))
                self._safety_stops += 1
                events.append((EVENT_SAFETY_STOP, f"stopped: {hazards.describe()}"))
            self._last_frame_s = time.monotonic()
            self._last_frame_stamp_s = stamp
            # Counted last: every command sent in reaction to this frame is already in commands_sent.
            self.frames_received += 1
            self._frame_cond.notify_all()
        if events:
            for kind, message in events:
                if kind == EVENT_SAFETY_STOP:
                    log.warning("safety stop: %s", message)
            self._emit(events)

    def _add_delta(self, delta: OdomDelta, distance_m: float) -> None:
        self._odometry.add(delta, distance_m)
        if self._maneuver is not None:
            self._maneuver.add(delta, distance_m)

    def _update_odometry(self, frame: StreamFrame, stamp: float) -> None:
        values = frame.values
        if self.model.odometry == "encoders":
            if 43 in values and 44 in values:
                gap_s = time.monotonic() - self._last_frame_s if self._last_frame_s else 0.0
                max_step = int((MAX_PLAUSIBLE_SPEED_MPS * gap_s + 0.05) / self._encoders.m_per_count)
                step = self._encoders.update(stamp, values[43], values[44], min(max_step, 32767))
                if step is not None:
                    self._add_delta(*step)
            return
        self._update_create1(values, stamp)

    def _update_create1(self, values: Mapping[int, int], stamp: float) -> None:
        if 20 in values:
            if self._c1_discard_read:
                self._c1_discard_read = False
            else:
                distance_mm, angle_deg = values.get(19, 0), values[20]
                self._add_delta(distance_angle_delta(stamp, distance_mm, angle_deg), distance_mm / 1000.0)
                self._c1_turn_gain = _calibrated(self._c1_turn_gain, math.radians(angle_deg),
                                                 self._c1_pending_turn_rad, math.radians(10.0))
                self._c1_distance_gain = _calibrated(self._c1_distance_gain, distance_mm / 1000.0,
                                                     self._c1_pending_m, 0.05)
            self._c1_pending_turn_rad = self._c1_pending_m = 0.0
            self._c1_frames_since_read = 0
            if self._c1_read_requested:
                self._c1_read_requested = False
                self._write(codec.stream(self.model.stream_packets))
            return
        left, right = self._command_mm_s
        # Predicted motion the robot has not reported yet, from the commanded wheel speeds.
        self._c1_pending_m += 0.0005 * (left + right) * STREAM_PERIOD_S
        self._c1_pending_turn_rad += 0.001 * (right - left) / self.model.wheelbase_m * STREAM_PERIOD_S
        self._c1_frames_since_read += 1
        if self._c1_stop_countdown is not None:
            self._c1_stop_countdown -= 1
        if self._c1_read_requested:
            return
        moving = (left, right) != (0, 0)
        due = (abs(self._c1_pending_turn_rad) >= CREATE1_READ_TURN_RAD
               or (moving and self._c1_frames_since_read >= CREATE1_READ_MAX_FRAMES)
               or self._c1_frames_since_read >= CREATE1_READ_IDLE_FRAMES
               or (self._c1_stop_countdown is not None and self._c1_stop_countdown <= 0))
        if due:
            self._c1_stop_countdown = None
            self._c1_read_requested = True
            self._write(codec.stream(self.model.stream_with_odometry))

    def _emit(self, events: list[tuple[str, str]]) -> None:
        if not events or not self._listeners:
            return
        status = self.status()
        for kind, message in events:
            event = RobotEvent(kind, message, status)
            for listener in list(self._listeners):
                try:
                    listener(event)
                except Exception:  # a broken listener must not kill the reader thread
                    log.exception("robot event listener failed on %s", kind)


def _calibrated(gain: float, measured: float, predicted: float, min_predicted: float) -> float:
    """Blend in measured / predicted when the prediction was big enough to judge and the ratio is sane."""
    if abs(predicted) < min_predicted:
        return gain
    ratio = measured / predicted
    return 0.5 * (gain + ratio) if 0.5 < ratio < 2.0 else gain
