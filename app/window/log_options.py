"""What the operator asked to open as a log, checked, and read: `LogOptions`, `probe`, `check`, `read_log`.

The options are those of `slamdesk log`: `--robot` and `--association` for
landmark logs (MRCLAM, Victoria Park folders), `--fov-deg` / `--range-m` (the
Kinect-like crop, `drivers/logs/crop.py`) for laser logs, `--lenient` for
both. `probe` says what a path is from its name and, for a folder, its
listing (nothing is read, so the dialog can call it on the GUI thread);
`check` refuses options that do not fit the log with a reason; `read_log`
reads it (on the thread pool) into the replay data of its kind.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from app.window.landmark_log import ASSOCIATIONS, NO_IDS, LandmarkLogData, grouped
from app.window.log_source import LogData, is_session_file, load_log, read_records
from app.window.read_progress import READ_SHARE, ReadProgress, Report, expected_records, stage
from drivers.logs.crop import check_fov, parse_range
from drivers.logs.mrclam import robot_files

LASER, MRCLAM, VICTORIA = "laser", "mrclam", "victoria"
LANDMARK_KINDS = (MRCLAM, VICTORIA)
ROBOT_FILE = re.compile(r"Robot(\d+)_Odometry\.dat$")


@dataclass(frozen=True, slots=True)
class LogOptions:
    """`slamdesk log`'s options for one log; None means the command line's default."""

    robot: int | None = None
    association: str | None = None  # None: the dataset's ids when it has them, else ours
    lenient: bool = False
    fov_deg: float | None = None
    range_m: tuple[float, float] | None = None

    @property
    def crops(self) -> bool:
        return self.fov_deg is not None or self.range_m is not None


@dataclass(frozen=True, slots=True)
class LogKind:
    """What a path holds, as far as its name and listing tell."""

    kind: str  # LASER (a file), MRCLAM or VICTORIA (folders)
    robots: tuple[int, ...] = ()  # the robots of a MRCLAM folder; () for a one-robot folder
    has_ids: bool = False  # sightings carry the dataset's landmark ids
    surveyed: bool = False  # surveyed landmark positions to compare with

    @property
    def landmarks(self) -> bool:
        return self.kind in LANDMARK_KINDS


def parse_options(robot: int | None, association: str | None, lenient: bool, fov_text: str,
                  range_text: str) -> LogOptions:
    """Options from the dialog's fields (empty text: no crop); a ValueError naming the field otherwise."""
    fov_text, range_text = fov_text.strip(), range_text.strip()
    fov = None
    if fov_text:
        try:
            fov = float(fov_text)
        except ValueError:
            raise ValueError(f"--fov-deg: expected an angle in degrees, got {fov_text!r}") from None
        check_fov(fov)
    return LogOptions(robot, association, lenient, fov, parse_range(range_text) if range_text else None)


def probe(path: Path) -> LogKind:
    """The kind of log at `path`; a ValueError (or FileNotFoundError) when it is none SlamDesk knows."""
    path = Path(path)
    if path.is_file():
        return LogKind(LASER)
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: no such log file or folder")
    if (path / "Barcodes.dat").is_file():
        robots = tuple(sorted(int(m.group(1)) for f in path.iterdir() if (m := ROBOT_FILE.match(f.name))))
        return LogKind(MRCLAM, robots, True, (path / "Landmark_Groundtruth.dat").is_file())
    if (path / "ObservationAngle.txt").is_file() or (path / "ufastslam_preextracted").is_dir():
        return LogKind(VICTORIA)
    raise ValueError(f"{path}: not a dataset folder SlamDesk knows (MRCLAM, Victoria Park); a laser log is a file")


def check(path: Path, kind: LogKind, options: LogOptions) -> None:
    """A ValueError with the reason when `options` do not fit the log at `path`."""
    if options.association is not None and options.association not in ASSOCIATIONS:
        raise ValueError(f"--association: expected {' or '.join(ASSOCIATIONS)}, got {options.association!r}")
    if not kind.landmarks:
        if options.robot is not None or options.association is not None:
            raise ValueError(f"{path.name}: --robot / --association are for landmark logs (a MRCLAM or "
                             "Victoria Park folder); this is a laser log")
        return
    if options.crops:
        raise ValueError(f"{path.name}: --fov-deg / --range-m crop laser scans; this log has landmark sightings only")
    if options.association == "ids" and not kind.has_ids:
        raise ValueError(f"{path.name}: association ids: this log {NO_IDS}")
    if kind.kind == MRCLAM and kind.robots:
        if options.robot is None and len(kind.robots) > 1:
            robots = ", ".join(str(r) for r in kind.robots)
            raise ValueError(f"{path.name} holds robots {robots}: choose one (--robot N)")
        if options.robot is not None and options.robot not in kind.robots:
            raise ValueError(f"{path.name}: no robot {options.robot} (robots {', '.join(map(str, kind.robots))})")
    elif options.robot is not None and kind.kind != MRCLAM:
        raise ValueError(f"{path.name}: --robot is for MRCLAM folders")


def chosen_robot(kind: LogKind, options: LogOptions) -> int | None:
    """The robot to read: the one asked for, or a folder's only one."""
    if options.robot is not None:
        return options.robot
    return kind.robots[0] if len(kind.robots) == 1 else None


def read_log(path: Path, options: LogOptions | None = None,
             progress: Report | None = None) -> LogData | LandmarkLogData | Path:
    """The log at `path` read as `options` say; the path itself when it is a session (MCAP) by another name.

    `progress` hears what the read is doing and how far it got (`read_progress`); it may raise to cancel."""
    path, options = Path(path), options or LogOptions()
    if is_session_file(path):
        return path
    kind = probe(path)
    check(path, kind, options)
    if not kind.landmarks:
        return load_log(path, "auto", options.lenient, options.fov_deg, options.range_m, progress)
    robot = chosen_robot(kind, options)
    if progress is not None:
        progress(ReadProgress(f"reading {path.name}" + (f" robot {robot}" if robot is not None else ""), 0.0))
    expected = expected_records(read_files(path, kind, robot), kind.kind)
    reader, records = read_records(path, kind.kind, robot, options.lenient, stage(progress, 0.0, READ_SHARE),
                                   expected)
    surveyed = tuple(getattr(reader, "truth", ()))
    return grouped(path, kind.kind, robot, options.association, records, surveyed,
                   int(getattr(reader, "skipped", 0)), stage(progress, READ_SHARE, 1.0))


def read_files(path: Path, kind: LogKind, robot: int | None) -> list[Path]:
    """The files the reader of a landmark log reads (for the size of the read): a MRCLAM robot's odometry and
    measurements, or a Victoria Park folder's tables."""
    if kind.kind == MRCLAM:
        return list(robot_files(path, robot))
    tables = path / "ufastslam_preextracted" if (path / "ufastslam_preextracted").is_dir() else path
    return sorted(tables.glob("*.txt"))
