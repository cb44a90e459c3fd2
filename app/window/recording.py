"""Recording from the window: the worker taps every tick into a `SessionRecorder`.

The recorder writes on its own thread and never blocks its callers; the tap
only forwards records and reports a small status record a few times a second.
Closing (which flushes the index) runs on a throwaway thread, so neither the
worker nor the GUI waits for the disk.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from app.window.records import SourceInfo
from app.window.source import SourceTick
from core.params import SlamParams
from core.records import Scan
from drivers.session import SessionRecorder

log = logging.getLogger(__name__)
STATUS_EVERY_S = 0.5


@dataclass(frozen=True, slots=True)
class RecordingStatus:
    path: Path
    elapsed_s: float
    bytes_written: int
    frames: int
    dropped_frames: int
    active: bool  # False once the recording is closed (or failed)
    error: str = ""


def app_version() -> str:
    try:
        return metadata.version("slamdesk")
    except metadata.PackageNotFoundError:
        return "0+unknown"


class RecordingTap:
    """Owned by the worker thread; `report` is called with a status now and then (from that thread)."""

    def __init__(self, path: Path, info: SourceInfo, params: SlamParams,
                 report: Callable[[RecordingStatus], None]) -> None:
        self.path = path
        self._recorder = SessionRecorder(path, source=info.name, app_version=app_version(), params=params,
                                         intrinsics=info.intrinsics, overwrite=True,
                                         metadata={"world": info.world} if info.world else None)
        self._params = params
        self._report = report
        self._started = time.monotonic()
        self._reported = 0.0
        self._warned_scan = False

    def record(self, tick: SourceTick, command: tuple[float, float], params: SlamParams) -> None:
        stamp = tick.frame.stamp_s
        if params is not self._params:
            self._recorder.record_params(stamp, params)
            self._params = params
        laser = getattr(tick, "laser", None)
        if laser is not None:  # before its frame, so a replay hands it to that frame (as `slamdesk sim --record`)
            self._record_scan(laser)
        self._recorder.record_frame(tick.frame, tick.odom, None, tick.record_truth)
        self._recorder.record_cmd_vel(stamp, *command)
        now = time.monotonic()
        if now - self._reported >= STATUS_EVERY_S:
            self._reported = now
            self._report(self.status(active=True))

    def _record_scan(self, scan: Scan) -> None:
        """A laser scan on /scan; one LaserScan cannot hold unevenly spaced beams, which are skipped (said once)."""
        try:
            self._recorder.record_scan(scan)
        except ValueError as error:
            if not self._warned_scan:
                log.warning("laser scans are not recorded: %s", error)
                self._warned_scan = True

    def status(self, active: bool, error: str = "") -> RecordingStatus:
        r = self._recorder
        failure = error or (str(r.error) if r.error is not None else "")
        return RecordingStatus(self.path, time.monotonic() - self._started, r.bytes_written, r.recorded_frames,
                               r.dropped_frames, active and not failure, failure)

    def close(self) -> None:
        """Finish the file on a background thread; the final status is reported from there."""
        recorder = self._recorder

        def finish() -> None:
            try:
                recorder.close(wait=True)
            except OSError as error:
                log.error("%s", error)
                self._report(self.status(active=False, error=str(error)))
                return
            log.info("recorded %s (%d frames, %d dropped)", self.path.name, recorder.recorded_frames,
                     recorder.dropped_frames)
            self._report(self.status(active=False))

        threading.Thread(target=finish, name="session-close", daemon=False).start()
