"""The TCP side of a simulated serial device: one client at a time on 127.0.0.1, like a serial port.

Shared by the simulated Create and the simulated lasers. The owner holds
`_lock` (device state), `_out_lock` (the connection for sending), `_events`
(a Condition for waiters), `_closing` (set on close), `_port`, `_listener`,
`_conn` and `connections`, and implements `_receive(conn)`; `_on_connect()`
runs with `_lock` held when a new client replaces the old one.
"""

from __future__ import annotations

import contextlib
import select
import socket
import threading


class OneClientSocket:
    _lock: threading.RLock
    _out_lock: threading.Lock
    _events: threading.Condition
    _closing: threading.Event
    _port: int
    _listener: socket.socket | None
    _conn: socket.socket | None
    connections: int

    def _receive(self, conn: socket.socket) -> None:
        raise NotImplementedError

    def _on_connect(self) -> None:
        """Per-connection state to reset when a client connects (called with `_lock` held)."""

    def _listen(self) -> None:
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", self._port))
        listener.listen(1)
        self._port = listener.getsockname()[1]
        self._listener = listener

    def _close_listener(self) -> None:
        if self._listener is not None:
            # shutdown first: a close alone leaves the socket listening while the loop thread still
            # waits on it, and a client connecting in that moment would be accepted after the unplug.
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
            self._on_connect()
            with self._out_lock:
                self._conn = conn
        with self._events:
            self.connections += 1
            self._events.notify_all()
