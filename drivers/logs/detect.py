"""Which reader reads a path: by the caller's choice, or from the folder layout, the name and the first lines."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Protocol

from drivers.logs.carmen import CarmenReader
from drivers.logs.dpslam import DpSlamReader
from drivers.logs.mines import LAYOUTS, MinesReader
from drivers.logs.mrclam import MrclamReader
from drivers.logs.records import LogRecord
from drivers.logs.text import open_text
from drivers.logs.victoria import VictoriaParkReader

FORMATS = ("carmen", "mines", "dpslam", "mrclam", "victoria")
CARMEN_MESSAGES = ("PARAM", "ODOM", "FLASER", "RLASER", "ROBOTLASER1", "ROBOTLASER2", "RAWLASER1", "SYNC", "TRUEPOS")


class LogSource(Protocol):
    path: Path

    @property
    def skipped(self) -> int: ...

    def messages(self) -> Iterator[LogRecord]: ...

    def close(self) -> None: ...


def detect_format(path: Path) -> str:
    path = Path(path)
    if path.is_dir():
        if (path / "Barcodes.dat").is_file():
            return "mrclam"
        if (path / "ObservationAngle.txt").is_file() or (path / "ufastslam_preextracted").is_dir():
            return "victoria"
        raise ValueError(f"{path}: not a dataset folder SlamDesk knows (MRCLAM, Victoria Park)")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such log file or folder")
    with open_text(path) as f:
        for _ in range(200):
            line = f.readline()
            if not line:
                break
            tokens = line.split()
            if not tokens or tokens[0].startswith("#"):
                continue
            if tokens[0] in CARMEN_MESSAGES:
                return "carmen"
            if tokens[0].upper() in ("ODOMETRY", "LASER"):
                return "dpslam"
            if len(tokens) in LAYOUTS and tokens[0].isdigit():
                return "mines"
            break
    raise ValueError(f"{path}: unknown log format (give --format {'|'.join(FORMATS)})")


def open_log(path: Path, fmt: str = "auto", robot: int | None = None, lenient: bool = False) -> LogSource:
    """The reader for `path`; `fmt` "auto" detects it."""
    fmt = detect_format(path) if fmt == "auto" else fmt
    if fmt == "carmen":
        return CarmenReader(path, lenient)
    if fmt == "mines":
        return MinesReader(path, lenient)
    if fmt == "dpslam":
        return DpSlamReader(path, lenient)
    if fmt == "mrclam":
        return MrclamReader(path, robot, lenient)
    if fmt == "victoria":
        return VictoriaParkReader(path, lenient)
    raise ValueError(f"unknown log format {fmt!r} (known: {', '.join(FORMATS)})")
