"""A one-client serial-over-TCP server: the transport shared by the simulated lasers.

The same transport as drivers/sim/create_server.py (drivers/sim/one_client_socket.py): 127.0.0.1 on a port the OS picks
(socket://127.0.0.1:PORT for pyserial), one client at a time like a serial port,
`unplug()` / `replug()` to pull and plug the cable, and a clock thread that calls
`_tick()` every `tick_s`. Subclasses implement `_on_bytes` and `_tick` and answer
with `_send`; one lock guards their state.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from types import TracebackType
from typing import Self

from drivers.sim.one_client_socket import OneClientSocket

log = logging.getLogger(__name__)


class SerialSocketServer(OneClientSocket):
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

    def _on_connect(self) -> None:  # a new client starts afresh
        self._on_disconnect()

    def _on_disconnect(self) -> None:  # called with self._lock held: a new client starts afresh
        """Reset per-connection state (a real device keeps streaming, but nobody listens)."""

    # --- transport -------------------------------------------------------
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
