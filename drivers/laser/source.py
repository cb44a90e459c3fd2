"""LaserSource: the lifecycle both scanners share (open/close, a driver thread, reconnects).

Lifecycle: Source(port) -> open() (or `with`) -> read()/scans()/status() -> close().
`port` is a device name (COM4, /dev/ttyACM0) or any pyserial URL
(socket://127.0.0.1:PORT for the simulated devices).

Threads: open() connects and runs the device handshake on the caller's thread (so a
wrong port or a silent device fails there, with a message), then a reader thread owns
the port: it feeds the incremental parser, queues immutable `Scan` records (angles in
the scanner's own frame, REP-103 counter-clockwise; the mount in `LaserParams` places
it on the robot), restarts the stream after `data_timeout_s` of silence and, after a
serial error, reports the link lost (read() raises LaserLinkLost with the reason) and
reconnects with backoff. Listeners are called on the reader thread: keep them short.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from enum import Enum
from types import TracebackType
from typing import Self

import serial

from core.records import Scan
from drivers.laser.errors import LaserError, LaserLinkLost, LaserTimeout, LaserUnavailable

log = logging.getLogger(__name__)

# pyserial raises SerialException (an OSError), and TypeError / AttributeError from a port closed under it.
SERIAL_ERRORS: tuple[type[BaseException], ...] = (
    serial.SerialException, OSError, ValueError, TypeError, AttributeError)
ScanListener = Callable[[Scan], None]
_RETRY_ERRORS: tuple[type[BaseException], ...] = (*SERIAL_ERRORS, LaserError)


class Link(Enum):
    CLOSED = "closed"
    CONNECTED = "connected"
    RECONNECTING = "reconnecting"


@dataclass(frozen=True, slots=True)
class LaserStatus:
    link: Link
    scans_received: int
    corrupt_frames: int
    last_error: str | None
    device: tuple[tuple[str, str], ...]


class LaserSource(ABC):
    name = "laser"

    def __init__(self, port: str, *, baud: int, data_timeout_s: float | None = 1.0,
                 reconnect_backoff_s: tuple[float, float] = (0.25, 4.0), queue_length: int = 8) -> None:
        self.port = port
        self.baud = baud
        self.data_timeout_s = data_timeout_s
        self.reconnect_backoff_s = reconnect_backoff_s
        self._cond = threading.Condition()
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self._serial: serial.SerialBase | None = None
        self._queue: deque[Scan] = deque(maxlen=queue_length)
        self._listeners: list[ScanListener] = []
        self._link = Link.CLOSED
        self._last_error: str | None = None
        self._last_data_s = 0.0
        self.device: dict[str, str] = {}
        self.scans_received = 0

    # --- lifecycle ---------------------------------------------------------
    def open(self, timeout_s: float | None = 2.0) -> Self:
        """Connect and start scanning; wait for the first scan unless timeout_s is None."""
        if self._link is not Link.CLOSED:
            raise LaserError(f"{self.name} on {self.port}: already open")
        self._closing.clear()
        try:
            self._connect()
        except SERIAL_ERRORS as error:
            raise LaserUnavailable(f"cannot open {self.port}: {error}") from error
        self._thread = threading.Thread(target=self._reader_loop, name=f"{self.name}[{self.port}]", daemon=True)
        self._thread.start()
        if timeout_s is not None:
            try:
                self.wait_for_scans(1, timeout_s)
            except LaserError:
                self.close()
                raise
        return self

    def close(self) -> None:
        """Stop the scanner (laser off, motor off) and release the port; safe to call twice."""
        if self._link is Link.CLOSED and self._thread is None:
            return
        self._closing.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._thread = None
        port, self._serial = self._serial, None
        if port is not None:
            with contextlib.suppress(*SERIAL_ERRORS):
                self._stop(port)
                port.flush()
            with contextlib.suppress(*SERIAL_ERRORS):
                port.close()
        with self._cond:
            self._link = Link.CLOSED
        log.info("%s on %s closed", self.name, self.port)

    def __enter__(self) -> Self:
        return self.open() if self._link is Link.CLOSED else self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def add_listener(self, listener: ScanListener) -> None:
        self._listeners.append(listener)

    # --- readings ----------------------------------------------------------
    def read(self, timeout_s: float = 1.0) -> Scan:
        """The oldest queued scan; LaserLinkLost when the link is down, LaserTimeout when none comes."""
        with self._cond:
            self._cond.wait_for(lambda: bool(self._queue) or self._link is not Link.CONNECTED
                                or self._closing.is_set(), timeout_s)
            if self._queue:
                return self._queue.popleft()
            if self._link is Link.CLOSED or self._closing.is_set():
                raise LaserError(f"{self.name} on {self.port} is not open")
            if self._link is Link.RECONNECTING:
                raise LaserLinkLost(self._last_error or f"serial link to {self.port} lost")
        raise LaserTimeout(f"no scan from the {self.name} on {self.port} within {timeout_s:g} s")

    def scans(self, timeout_s: float = 1.0) -> Iterator[Scan]:
        """Scans until closed; a lost link or a silent scanner raises."""
        while self._link is not Link.CLOSED and not self._closing.is_set():
            yield self.read(timeout_s)

    def wait_for_scans(self, count: int, timeout_s: float) -> None:
        """Block until `count` scans have arrived since open; raise like read() if they do not."""
        with self._cond:
            done = self._cond.wait_for(lambda: self.scans_received >= count or self._link is not Link.CONNECTED
                                       or self._closing.is_set(), timeout_s)
            if self.scans_received >= count:
                return
            if done and self._link is Link.RECONNECTING:
                raise LaserLinkLost(self._last_error or f"serial link to {self.port} lost")
        raise LaserTimeout(f"no scan from {self.port} within {timeout_s:g} s (is it a {self.name}, and is it on?)")

    def status(self) -> LaserStatus:
        with self._cond:
            return LaserStatus(self._link, self.scans_received, self.corrupt_frames, self._last_error,
                               tuple(sorted(self.device.items())))

    @property
    def is_open(self) -> bool:
        return self._link is not Link.CLOSED

    # --- subclass hooks ------------------------------------------------------
    @property
    @abstractmethod
    def corrupt_frames(self) -> int:
        """Frames dropped because a check failed (checksum, check bits, structure)."""

    @abstractmethod
    def _handshake(self, port: serial.SerialBase) -> None:
        """Identify the device and start its scan stream; raise LaserUnavailable if it does not answer."""

    @abstractmethod
    def _feed(self, data: bytes, now_s: float) -> list[Scan]:
        """Parse bytes from the port into complete scans."""

    @abstractmethod
    def _stop(self, port: serial.SerialBase) -> None:
        """Stop the stream and the laser or motor before the port closes."""

    # --- internals -----------------------------------------------------------
    def _connect(self) -> None:
        port = serial.serial_for_url(self.port, baudrate=self.baud, timeout=0.02, write_timeout=0.5)
        try:
            self._handshake(port)
        except BaseException:
            with contextlib.suppress(*SERIAL_ERRORS):
                port.close()
            raise
        self._serial = port
        with self._cond:
            self._link = Link.CONNECTED
            self._last_data_s = time.monotonic()
            self._cond.notify_all()
        log.info("%s connected on %s", self.name, self.port)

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
                except _RETRY_ERRORS as error:
                    backoff_s = min(2.0 * backoff_s, self.reconnect_backoff_s[1])
                    log.debug("reconnect to %s failed (%s); next try in %.2f s", self.port, error, backoff_s)
                continue
            try:
                data = port.read(4096)
            except SERIAL_ERRORS as error:
                if not self._closing.is_set():
                    self._link_lost(error)
                continue
            self._on_data(port, data)

    def _on_data(self, port: serial.SerialBase, data: bytes) -> None:
        now = time.monotonic()
        if not data:
            if self.data_timeout_s is not None and now - self._last_data_s > self.data_timeout_s:
                self._restart(port)
            return
        self._last_data_s = now
        scans = self._feed(data, now)
        if not scans:
            return
        with self._cond:
            self._queue.extend(scans)
            self.scans_received += len(scans)
            self._cond.notify_all()
        for scan in scans:
            for listener in list(self._listeners):
                try:
                    listener(scan)
                except Exception:  # a broken listener must not kill the reader thread
                    log.exception("laser scan listener failed")

    def _restart(self, port: serial.SerialBase) -> None:
        self._last_data_s = time.monotonic()
        message = f"no data from the {self.name} on {self.port} for {self.data_timeout_s:g} s; restarting the scan"
        log.warning(message)
        with self._cond:
            self._last_error = message
        try:
            self._handshake(port)
        except _RETRY_ERRORS as error:
            self._link_lost(error)

    def _link_lost(self, error: BaseException) -> None:
        message = f"serial link to the {self.name} on {self.port} lost: {error or type(error).__name__}"
        log.error("%s; reconnecting", message)
        port, self._serial = self._serial, None
        if port is not None:
            with contextlib.suppress(*SERIAL_ERRORS):
                port.close()
        with self._cond:
            self._last_error = message
            self._link = Link.RECONNECTING
            self._cond.notify_all()


def exchange(port: serial.SerialBase, request: bytes, feed: Callable[[bytes], Sequence[object]],
             want: Callable[[object], bool], timeout_s: float) -> object | None:
    """Send `request`, then read until `feed` yields a message that `want` accepts (None on timeout)."""
    if request:
        port.write(request)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        data = port.read(4096)
        if not data:
            continue
        for message in feed(data):
            if want(message):
                return message
    return None
