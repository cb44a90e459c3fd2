"""Dataset log parsing time: intel.clf.bz2 from ../shared/data, when that folder is there."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from drivers.logs.carmen import CarmenReader

log = logging.getLogger(__name__)
INTEL = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "radish" / "intel.clf.bz2"


def run(path: Path = INTEL) -> dict[str, float]:
    if not path.is_file():
        log.info("%s not found: log_parse_intel_s skipped", path)
        return {}
    start = time.perf_counter()
    with CarmenReader(path) as reader:
        scans = sum(1 for _ in reader.messages())
    elapsed = time.perf_counter() - start
    log.debug("%d records in %.2f s", scans, elapsed)
    return {"log_parse_intel_s": round(elapsed, 3)}
