"""What Tools > Sweep runs on: the simulated world the window shows, the session it replays, or the open log
with the options it was opened with.

A log is swept through `slamdesk log`, so its `[[inputs]]` table carries the
options the window read it with (`log_options.LogOptions`): `robot` for a
MRCLAM folder of several robots, `lenient`, and a laser log's `fov_deg` /
`range_m` crop. The sweep spec has no `association` key yet
(`app.sweep.spec.INPUT_KEYS`): `slamdesk log` then takes the dataset's ids when
the log has them, which is the window's default too; a log opened with our
association on a log with ids cannot be swept as it replays, and
`SweepSource.problem` says so instead of sweeping another run than the one on
screen.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from app.sweep.spec import INPUT_KEYS
from app.window.landmark_log import LandmarkLogData
from app.window.log_options import LogOptions

if TYPE_CHECKING:
    from app.window.main_window import MainWindow

LANDMARK_METRIC = "landmark_rmse_m.slam"  # a landmark log with surveyed landmarks has no pose truth


@dataclass(frozen=True, slots=True)
class SweepSource:
    """What the sweep runs on, and for a log the `[[inputs]]` options of `slamdesk log` it was opened with."""

    kind: str  # "sim" | "session" | "log"
    world: str = "lab"
    seed: int = 1
    drive: str = "loop"
    path: str = ""
    options: tuple[tuple[str, object], ...] = ()  # e.g. (("robot", 3), ("association", "ours"))
    landmarks: bool = False  # a landmark log: only the landmark EKF runs it
    surveyed: bool = False  # ... with surveyed landmarks to score the map against
    problem: str = ""  # why this source cannot be swept as the window replays it ("" if it can)

    def describe(self) -> str:
        if self.kind in ("session", "log"):
            shown = ", ".join(f"{k} {_shown(v)}" for k, v in self.options)
            return f"{self.kind} {Path(self.path).name}" + (f" ({shown})" if shown else "")
        return f"simulated {self.world}, seed {self.seed}, {self.drive} drive"


def _shown(value: object) -> str:
    return "on" if value is True else str(value)


def log_input_options(options: LogOptions, data: LandmarkLogData | None) -> tuple[tuple[tuple[str, object], ...], str]:
    """The `[[inputs]]` options of a log opened with `options` (`data` as read), and a problem, if any."""
    allowed = INPUT_KEYS["log"]
    out: list[tuple[str, object]] = []
    problem = ""
    if options.robot is not None:
        out.append(("robot", options.robot))
    if isinstance(data, LandmarkLogData):
        default = "ids" if all(b.has_ids for b in data.batches) else "ours"  # `slamdesk log`'s own choice
        if "association" in allowed:
            out.append(("association", data.association))
        elif data.association != default:
            problem = (f"the log replays with association {data.association}, and a sweep spec cannot say so yet "
                       f"(slamdesk sweep would run association {default}): reopen it with {default} to sweep it")
    if options.lenient:
        out.append(("lenient", True))
    if options.fov_deg is not None:
        out.append(("fov_deg", options.fov_deg))
    if options.range_m is not None:
        out.append(("range_m", f"{options.range_m[0]:g}:{options.range_m[1]:g}"))
    return tuple(out), problem


def sweep_source(window: MainWindow) -> SweepSource:
    """The window's source as a sweep input: the open log, the session replayed, else the simulated world."""
    replay, replayed = window.replay_path, window.log_replay
    options = replayed.options
    if replay is not None and options is not None:
        data = replayed.landmark_log
        found, problem = log_input_options(options, data)
        return SweepSource("log", path=str(replay), options=found, landmarks=data is not None,
                           surveyed=data is not None and bool(data.surveyed), problem=problem)
    if replay is not None:
        return SweepSource("session", path=str(replay))
    choice = window.last_choice()
    return SweepSource("sim", world=choice.world, seed=choice.seed)
