"""How far reading a log got, as a fraction of the whole read: the percentage of File > Open log's progress box.

Reading a log has two stages: the reader's records (the first `READ_SHARE` of
the bar, about the share of the time they take on the shared MRCLAM, Victoria
Park and Radish logs), then turning them into what the replay steps through
(a landmark log's batches, a laser log's scans), whose size is known by then,
so that stage's fraction is exact. The reader's stage has no size until it
ends (the readers do not say how far into their files they are): its
fraction is the records so far over the number the input's size suggests
(`expected_records`, from the bytes per record of each kind of log measured on
the shared data), and once the records outrun that estimate the bar only
closes in on the stage's end: it never goes back, and never shows a stage done
before it is. A table reader (MRCLAM, Victoria Park) parses its files before
it hands out its first record, so the bar waits at 0 % while it does.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

READ_SHARE = 0.85  # of the bar for the reader's records; the grouping (or the laser steps) takes the rest
KNEE = 0.9  # the reader's stage follows the estimate linearly up to here, then closes in on its end
# Input bytes per record the reader hands out, measured on ../shared/data: MRCLAM Dataset1 robot 1 32.5,
# MRCLAM9 robot 3 29.6; Victoria Park 63; intel / fr079 / mit-csail .clf.bz2 42 / 81 / 136; a plain intel
# excerpt 305.
BYTES_PER_RECORD = {"mrclam": 31.0, "victoria": 63.0, "compressed": 80.0, "plain": 300.0}
COMPRESSED_MAGIC = (b"BZh", b"\x1f\x8b")  # bz2, gzip: what drivers/logs/text.py decompresses


@dataclass(frozen=True, slots=True)
class ReadProgress:
    """What the read is doing and how far the whole read got (0..1)."""

    text: str
    fraction: float

    @property
    def percent(self) -> int:
        return round(100.0 * min(1.0, max(0.0, self.fraction)))


Report = Callable[[ReadProgress], None]  # may raise to cancel the read
StageReport = Callable[[str, float], None]  # (text, fraction of the stage done)


def stage(report: Report | None, lo: float, hi: float) -> StageReport | None:
    """A stage's reports (its own fraction 0..1) placed on lo..hi of the whole read."""
    if report is None:
        return None
    whole = report

    def told(text: str, fraction: float) -> None:
        whole(ReadProgress(text, lo + (hi - lo) * min(1.0, max(0.0, fraction))))

    return told


def records_fraction(records: int, expected: int) -> float:
    """The reader's stage done, below 1: records over the expected number, closing in on 1 beyond `KNEE`."""
    if expected <= 0:
        return 0.0
    share = records / expected
    return share if share <= KNEE else 1.0 - (1.0 - KNEE) * KNEE / share


def expected_records(files: Iterable[Path], kind: str) -> int:
    """How many records a reader makes of `files` (a log of `kind`: "mrclam", "victoria" or a laser log)."""
    total = 0.0
    for path in files:
        size = path.stat().st_size if path.is_file() else 0
        per = BYTES_PER_RECORD.get(kind) or BYTES_PER_RECORD["compressed" if _compressed(path) else "plain"]
        total += size / per
    return max(1, round(total))


def _compressed(path: Path) -> bool:
    try:
        with path.open("rb") as probe:
            return probe.read(3).startswith(COMPRESSED_MAGIC)
    except OSError:
        return False
