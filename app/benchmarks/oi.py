"""Benchmark: the OI stream parser on the Create 2 odometry stream, fed in serial-read-sized chunks."""

from __future__ import annotations

import statistics
import time

import numpy as np

from drivers.create import codec
from drivers.create.models import STREAM_PERIOD_S
from drivers.create.parser import StreamParser

LAYOUT = (7, 43, 44, 35, 25, 22)
FRAMES = 4000
REPEATS = 7


def _stream(rng: np.random.Generator) -> bytes:
    """FRAMES frames of moving encoders, with a line of Create 2 chatter every 500 frames."""
    parts = []
    left = right = 65000
    for i in range(FRAMES):
        left = (left + int(rng.integers(0, 18))) % 65536
        right = (right + int(rng.integers(0, 18))) % 65536
        values = {7: 0, 43: left, 44: right, 35: 2, 25: 2100, 22: 15600}
        parts.append(codec.encode_stream_frame(LAYOUT, values))
        if i % 500 == 499:
            parts.append(b"battery-current-zero 258\r\n")
    return b"".join(parts)


def run() -> dict[str, float]:
    rng = np.random.default_rng(0)
    data = _stream(rng)
    # A reader thread gets whatever arrived since its last read: 1 to about 2 frames' worth.
    cuts = np.cumsum(rng.integers(1, 48, size=len(data)))
    cuts = cuts[cuts < len(data)]
    chunks = [data[a:b] for a, b in zip([0, *cuts.tolist()], [*cuts.tolist(), len(data)], strict=True)]
    per_frame_us = []
    for _ in range(REPEATS):
        parser = StreamParser([LAYOUT])
        start = time.perf_counter()
        frames = 0
        for chunk in chunks:
            frames += len(parser.feed(chunk))
        elapsed = time.perf_counter() - start
        if frames != FRAMES:
            raise RuntimeError(f"benchmark parser recovered {frames} of {FRAMES} frames")
        per_frame_us.append(elapsed / frames * 1e6)
    median_us = statistics.median(per_frame_us)
    return {
        "oi_parse_us_per_frame": round(median_us, 3),
        "oi_parse_cpu_pct_at_15ms": round(median_us * 1e-6 / STREAM_PERIOD_S * 100.0, 4),
    }
