"""Ground-truth relation files and TUM trajectories, for `slamdesk relations`.

Relations: one per line, either the Freiburg benchmark layout `t1 t2 x y z
roll pitch yaw` (8 numbers; z, roll, pitch must be 0 in 2D) or `t1 t2 dx dy
dyaw` (5 numbers). TUM: `t tx ty tz qx qy qz qw`; the yaw is taken from the
quaternion (a rotation about z only is expected).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from core.relations import Relation
from drivers.logs.text import LineReader, LogFormatError, parse_floats


def read_relations(path: Path, lenient: bool = False) -> tuple[list[Relation], int]:
    """The relations of a file and how many malformed lines were skipped (lenient only)."""
    reader = LineReader(Path(path), lenient)
    out: list[Relation] = []
    for line_no, text in reader.lines():
        if text.startswith("#"):
            continue
        tokens = text.split()
        try:
            if len(tokens) not in (5, 8):
                raise LogFormatError(reader.path, line_no, f"expected 5 or 8 numbers, got {len(tokens)}")
            v = parse_floats(reader.path, line_no, tokens, "relation")
            yaw = v[7] if len(v) == 8 else v[4]
            out.append(Relation(float(v[0]), float(v[1]), float(v[2]), float(v[3]), float(yaw)))
        except LogFormatError as error:
            reader.reject(line_no, error.reason)
    return out, reader.skipped


def read_tum(path: Path, lenient: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Stamps (N,) and poses (N, 3: x, y, yaw) of a TUM trajectory."""
    reader = LineReader(Path(path), lenient)
    stamps: list[float] = []
    poses: list[tuple[float, float, float]] = []
    for line_no, text in reader.lines():
        if text.startswith("#"):
            continue
        tokens = text.split()
        try:
            if len(tokens) != 8:
                raise LogFormatError(reader.path, line_no, f"TUM: expected 8 numbers, got {len(tokens)}")
            t, x, y, _z, qx, qy, qz, qw = (float(v) for v in parse_floats(reader.path, line_no, tokens, "TUM"))
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            stamps.append(t)
            poses.append((x, y, yaw))
        except LogFormatError as error:
            reader.reject(line_no, error.reason)
    if not stamps:
        raise ValueError(f"{reader.path}: no poses")
    return np.array(stamps), np.array(poses)
