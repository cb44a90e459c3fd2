"""Teleoperation intent: which directions are held, at what speed, and the emergency stop.

Holding drives and releasing stops. While anything is held the command is
re-sent every 100 ms, because the worker's dead-man stops the robot when
commands stop arriving (a lost key-release or a frozen GUI therefore stops it).
"""

from __future__ import annotations

import logging

from PySide6.QtCore import QObject, QTimer, Signal

log = logging.getLogger(__name__)

DIRECTIONS = ("forward", "back", "left", "right")
TURN_RADIUS_M = 0.25  # turning rate = speed / radius, so one slider sets both
HEARTBEAT_MS = 100


class TeleopController(QObject):
    command = Signal(float, float)  # v m/s, omega rad/s
    estop_changed = Signal(bool)

    def __init__(self, speed_mps: float = 0.2, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._held: set[str] = set()
        self._speed_mps = speed_mps
        self._estop = False
        self._heartbeat = QTimer(self)
        self._heartbeat.setInterval(HEARTBEAT_MS)
        self._heartbeat.timeout.connect(self._emit)

    @property
    def speed_mps(self) -> float:
        return self._speed_mps

    @property
    def estop(self) -> bool:
        return self._estop

    @property
    def held(self) -> frozenset[str]:
        return frozenset(self._held)

    def current(self) -> tuple[float, float]:
        if self._estop:
            return 0.0, 0.0
        h = self._held
        v = self._speed_mps * (("forward" in h) - ("back" in h))
        omega = self._speed_mps / TURN_RADIUS_M * (("left" in h) - ("right" in h))
        return float(v), float(omega)

    def press(self, direction: str) -> None:
        if direction not in DIRECTIONS:
            raise ValueError(f"unknown direction {direction!r}")
        if self._estop or direction in self._held:
            return
        self._held.add(direction)
        self._changed()

    def release(self, direction: str) -> None:
        if direction in self._held:
            self._held.discard(direction)
            self._changed()

    def stop(self) -> None:
        """Release everything and send one explicit zero command."""
        self._held.clear()
        self._changed()

    def set_speed(self, speed_mps: float) -> None:
        self._speed_mps = max(0.0, float(speed_mps))
        if self._held:
            self._emit()

    def set_estop(self, engaged: bool) -> None:
        if engaged == self._estop:
            return
        self._estop = engaged
        self._held.clear()
        log.warning("emergency stop %s", "engaged" if engaged else "released")
        self.estop_changed.emit(engaged)
        self._changed()

    def _changed(self) -> None:
        if self._held:
            self._heartbeat.start()
        else:
            self._heartbeat.stop()
        self._emit()

    def _emit(self) -> None:
        self.command.emit(*self.current())
