"""The GUI-side handle on one worker thread: start, forward intent, stop.

All calls into the worker go through this object's signals, so they are
queued into the worker thread; nothing here waits for the worker except the
bounded join on application exit.
"""

from __future__ import annotations

import logging
from typing import Any

from PySide6.QtCore import QObject, QThread, Signal, Slot

from app.window.worker import SlamWorker, SourceFactory
from core.params import SlamParams
from drivers.sim.drive_script import DriveScript

log = logging.getLogger(__name__)


class Session(QObject):
    """Relays the current worker's signals; a closed worker's late signals are dropped."""

    update_ready = Signal(object)
    opened = Signal(object)
    link_changed = Signal(str)
    failed = Signal(str)
    run_complete = Signal()
    restarted = Signal()
    recording = Signal(object)  # RecordingStatus
    graph_ready = Signal(str, object)  # (path, PoseGraph) to write as g2o
    command_failed = Signal(str)

    # Outgoing, connected to the worker's slots (queued: the worker lives in another thread).
    _command = Signal(float, float)
    _params = Signal(object)
    _estop = Signal(bool)
    _autopilot = Signal(object)
    _paused = Signal(bool)
    _stop = Signal()
    _record = Signal(object)
    _stop_record = Signal()
    _speed = Signal(float)
    _step = Signal()
    _seek = Signal(float)
    _graph_command = Signal(object)
    _export_graph = Signal(str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._worker: SlamWorker | None = None
        self._thread: QThread | None = None
        self._retired: list[tuple[SlamWorker, QThread]] = []

    @property
    def active(self) -> bool:
        return self._worker is not None

    def open(self, factory: SourceFactory, params: SlamParams, tick_interval_ms: int = 33,
             stop_at_s: float | None = None, estop: bool = False) -> None:
        self.close()
        worker = SlamWorker(factory, params, tick_interval_ms, stop_at_s)
        thread = QThread()
        thread.setObjectName("slam-worker")
        worker.moveToThread(thread)
        for ours, theirs in self._pairs(worker):
            ours.connect(theirs)
        thread.started.connect(worker.start)
        self._worker, self._thread = worker, thread
        thread.start()
        if estop:
            self._estop.emit(True)

    def _pairs(self, worker: SlamWorker) -> list[tuple[Any, Any]]:
        return [
            (worker.update_ready, self.update_ready), (worker.opened, self.opened),
            (worker.link_changed, self.link_changed), (worker.failed, self.failed),
            (worker.run_complete, self.run_complete), (worker.restarted, self.restarted),
            (worker.recording, self.recording), (self._record, worker.start_recording),
            (self._stop_record, worker.stop_recording), (self._speed, worker.set_speed),
            (self._step, worker.step_once), (self._seek, worker.seek),
            (self._command, worker.set_command), (self._params, worker.set_params),
            (self._estop, worker.set_estop), (self._autopilot, worker.set_autopilot),
            (self._paused, worker.set_paused), (self._stop, worker.stop),
            (worker.graph_ready, self.graph_ready), (worker.command_failed, self.command_failed),
            (self._graph_command, worker.apply_graph_command), (self._export_graph, worker.export_graph),
        ]

    def close(self, wait_ms: int = 0) -> None:
        """Ask the worker to stop the robot and end; with wait_ms, join the thread (exit only)."""
        worker, thread = self._worker, self._thread
        if worker is None or thread is None:
            self._join_retired(wait_ms)
            return
        self._stop.emit()
        for ours, theirs in self._pairs(worker):
            ours.disconnect(theirs)
        self._worker = self._thread = None
        self._retired.append((worker, thread))
        thread.finished.connect(self._forget_finished)
        self.link_changed.emit("closed")
        self._join_retired(wait_ms)

    def _join_retired(self, wait_ms: int) -> None:
        if wait_ms <= 0:
            return
        for _, thread in list(self._retired):
            if not thread.wait(wait_ms):
                log.warning("worker thread did not stop within %d ms", wait_ms)
        self._forget_finished()

    @Slot()
    def _forget_finished(self) -> None:
        self._retired = [(w, t) for w, t in self._retired if not t.isFinished()]

    # --- intent ----------------------------------------------------------------------
    def send_command(self, v_mps: float, omega_radps: float) -> None:
        self._command.emit(v_mps, omega_radps)

    def send_params(self, params: SlamParams) -> None:
        self._params.emit(params)

    def send_estop(self, engaged: bool) -> None:
        self._estop.emit(engaged)

    def send_autopilot(self, script: DriveScript | None) -> None:
        self._autopilot.emit(script)

    def send_paused(self, paused: bool) -> None:
        self._paused.emit(paused)

    def start_recording(self, path: object) -> None:
        self._record.emit(path)

    def stop_recording(self) -> None:
        self._stop_record.emit()

    def send_speed(self, speed: float) -> None:
        self._speed.emit(speed)

    def send_step(self) -> None:
        self._step.emit()

    def send_seek(self, session_s: float) -> None:
        self._seek.emit(session_s)

    def send_graph_command(self, command: object) -> None:
        """A pose-graph command (`graph_commands.RejectClosure`): the worker applies it to its state."""
        self._graph_command.emit(command)

    def request_graph(self, path: str) -> None:
        """Ask the worker for the pose graph; it answers with `graph_ready(path, graph)`."""
        self._export_graph.emit(path)
