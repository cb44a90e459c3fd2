"""A one-client serial-over-TCP server: the transport shared by the simulated lasers.

The same pattern as drivers/sim/create_server.py: 127.0.0.1 on a port the OS picks
(socket://127.0.0.1:PORT for pyserial), one client at a time like a serial port,
`unplug()` / `replug()` to pull and plug the cable, and a clock thread that calls
`_tick()` every `tick_s`. Subclasses implement `_on_bytes` and `_tick` and answer
with `_send`; one lock guards their state.
"""

from __future__ import annotations

import contextlib
import logging
import select
import socket
import threading
import time
from types import TracebackType
from typing import Self

log = logging.getLogger(__name__)


class SerialSocketServer:
    name = "simulated device"

    def __init__(self, *, port: int = 0, tick_s: float = 0.01) -> None:
        self._port = port
        self.tick_s = tick_s
        self._lock = threading.RLock()
        self._out_lock = threading.Lock()
        self._events = threading.Condition()
        self._closing = threading.Event()
        self._threads: list[threading.Thread] = []
        self._listener: socket.socket | None = None
        self._conn: socket.socket | None = None
        self.connections = 0
        self.bytes_received = 0

    # --- lifecycle -------------------------------------------------------
    def start(self) -> Self:
        self._listen()
        for target, name in ((self._socket_loop, "socket"), (self._clock_loop, "clock")):
            thread = threading.Thread(target=target, name=f"{self.name}-{name}", daemon=True)
            thread.start()
            self._threads.append(thread)
        log.info("%s on %s", self.name, self.url)
        return self

    def close(self) -> None:
        self._closing.set()
        with self._lock:
            self._drop_connection()
            self._close_listener()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._threads.clear()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self._port}"

    def unplug(self) -> None:
        """Pull the cable: drop the connection and stop listening."""
        with self._lock:
            self._drop_connection()
            self._close_listener()
            self._on_disconnect()
        log.info("%s unplugged", self.name)

    def replug(self) -> None:
        with self._lock:
            if self._listener is None:
                self._listen()

    def wait_for_connection(self, count: int, timeout_s: float) -> bool:
        with self._events:
            return self._events.wait_for(lambda: self.connections >= count, timeout_s)

    def inject(self, data: bytes) -> None:
        """Send raw bytes to the client (noise) as if the device had."""
        self._send(data)

    # --- subclass hooks --------------------------------------------------
    def _on_bytes(self, data: bytes) -> None:  # called with self._lock held
        raise NotImplementedError

    def _tick(self, now_s: float) -> None:  # called with self._lock held
        raise NotImplementedError

    def _on_disconnect(self) -> None:  # called with self._lock held: a new client starts afresh
        """Reset per-connection state (a real device keeps streaming, but nobody listens)."""

    # --- transport -------------------------------------------------------
    def _listen(self) -> None:
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", self._port))
        listener.listen(1)
        self._port = listener.getsockname()[1]
        self._listener = listener

    def _close_listener(self) -> None:
        if self._listener is not None:
            # shutdown first, as the Create server does: a close alone can leave it accepting for a moment.
            with contextlib.suppress(OSError):
                self._listener.shutdown(socket.SHUT_RDWR)
            self._listener.close()
            self._listener = None

    def _drop_connection(self) -> None:
        with self._out_lock:
            conn, self._conn = self._conn, None
        if conn is not None:
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)
            conn.close()

    def _socket_loop(self) -> None:
        while not self._closing.is_set():
            with self._lock:
                listener, conn = self._listener, self._conn
            watch = [s for s in (listener, conn) if s is not None]
            if not watch:
                self._closing.wait(0.02)
                continue
            try:
                readable, _, _ = select.select(watch, [], [], 0.05)
            except (OSError, ValueError):
                continue  # a socket closed under us (unplug); look again
            for sock in readable:
                if sock is listener:
                    self._accept(sock)
                elif sock is conn:
                    self._receive(sock)

    def _accept(self, listener: socket.socket) -> None:
        try:
            conn, _ = listener.accept()
        except OSError:
            return
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.settimeout(0.5)
        with self._lock:
            self._drop_connection()  # one client at a time, like a serial port
            self._on_disconnect()
            with self._out_lock:
                self._conn = conn
        with self._events:
            self.connections += 1
            self._events.notify_all()

    def _receive(self, conn: socket.socket) -> None:
        try:
            data = conn.recv(4096)
        except OSError:
            data = b""
        with self._lock:
            if not data:
                if self._conn is conn:
                    self._drop_connection()
                    self._on_disconnect()
                return
            self.bytes_received += len(data)
            self._on_bytes(data)

    def _send(self, data: bytes) -> None:
        with self._out_lock:
            conn = self._conn
            if conn is None:
                return
            try:
                conn.sendall(data)
            except OSError:
                self._conn = None
                conn.close()

    def _clock_loop(self) -> None:
        next_s = time.monotonic()
        while not self._closing.is_set():
            next_s += self.tick_s
            delay = next_s - time.monotonic()
            if delay > 0:
                self._closing.wait(delay)
            elif delay < -0.2:
                next_s = time.monotonic()  # fell far behind (debugger, loaded CI): do not burst
            with self._lock:
                self._tick(time.monotonic())
