"""Line-oriented reading shared by the text log readers: plain, .bz2 or .gz, with strict or lenient errors."""

from __future__ import annotations

import bz2
import gzip
import io
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from drivers.logs.records import LogRecord

log = logging.getLogger(__name__)


class LogFormatError(ValueError):
    """A malformed line: the message names the file and the 1-based line number."""

    def __init__(self, path: Path, line_no: int, reason: str) -> None:
        super().__init__(f"{path}:{line_no}: {reason}")
        self.path = path
        self.line_no = line_no
        self.reason = reason


def open_text(path: Path) -> IO[str]:
    """Open a text log, decompressing .bz2 and .gz by their magic bytes (not only the suffix)."""
    with path.open("rb") as probe:
        magic = probe.read(3)
    raw: IO[bytes]
    if magic == b"BZh":
        raw = bz2.open(path, "rb")  # noqa: SIM115 (returned open, closed by the caller)
    elif magic[:2] == b"\x1f\x8b":
        raw = gzip.open(path, "rb")  # type: ignore[assignment]  # noqa: SIM115
    else:
        raw = path.open("rb")  # noqa: SIM115
    # Latin-1 never fails to decode, so a stray byte is reported by the parser with its line number.
    return io.TextIOWrapper(raw, encoding="latin-1", newline=None)


class LineReader:
    """Numbered lines of a text log, and the policy for malformed ones.

    Strict (the default): `reject` raises `LogFormatError`. Lenient: it logs,
    counts the line in `skipped` and the reader moves on.
    """

    def __init__(self, path: Path, lenient: bool = False) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such log file")
        self.lenient = lenient
        self.skipped = 0
        self._file: IO[str] | None = None

    def lines(self) -> Iterator[tuple[int, str]]:
        """(line number, stripped text) for every line that is not blank."""
        self.close()
        self._file = open_text(self.path)
        try:
            for number, line in enumerate(self._file, start=1):
                text = line.strip()
                if text:
                    yield number, text
        finally:
            self.close()

    def reject(self, line_no: int, reason: str) -> None:
        error = LogFormatError(self.path, line_no, reason)
        if not self.lenient:
            raise error
        self.skipped += 1
        log.warning("skipped %s", error)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def parse_floats(path: Path, line_no: int, tokens: list[str], what: str) -> NDArray[np.float64]:
    """Floats from tokens; a token that is not a finite number is a format error (never a silent NaN)."""
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError as error:
        raise LogFormatError(path, line_no, f"{what}: {error}") from error
    if not np.all(np.isfinite(values)):
        bad = tokens[int(np.flatnonzero(~np.isfinite(values))[0])]
        raise LogFormatError(path, line_no, f"{what}: {bad!r} is not a finite number")
    return values


def parse_int(path: Path, line_no: int, token: str, what: str) -> int:
    try:
        return int(token)
    except ValueError as error:
        raise LogFormatError(path, line_no, f"{what}: expected an integer, got {token!r}") from error


class TextLogReader:
    """Base of the line-per-message readers: `messages()` parses each line with `parse_line`.

    A subclass raises `LogFormatError` for a malformed line; the strict or
    lenient policy is applied here, once for every format.
    """

    def __init__(self, path: Path, lenient: bool = False) -> None:
        self._lines = LineReader(Path(path), lenient)
        self.path = self._lines.path

    @property
    def skipped(self) -> int:
        """Malformed lines skipped under `lenient`."""
        return self._lines.skipped

    def messages(self) -> Iterator[LogRecord]:
        self.reset()
        for line_no, text in self._lines.lines():
            if text.startswith("#"):
                continue
            try:
                records = self.parse_line(line_no, text.split())
            except LogFormatError as error:
                self._lines.reject(line_no, error.reason)
                continue
            yield from records
        yield from self.finish()

    def reset(self) -> None:
        """Forget the state of a previous pass (messages() may be called again)."""

    def parse_line(self, line_no: int, tokens: list[str]) -> list[LogRecord]:
        raise NotImplementedError

    def finish(self) -> list[LogRecord]:
        """Records owed at the end of the file (a reader that pairs lines may hold one back)."""
        return []

    def error(self, line_no: int, reason: str) -> LogFormatError:
        return LogFormatError(self.path, line_no, reason)

    def floats(self, line_no: int, tokens: list[str], what: str) -> NDArray[np.float64]:
        return parse_floats(self.path, line_no, tokens, what)

    def close(self) -> None:
        self._lines.close()

    def __enter__(self) -> TextLogReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
