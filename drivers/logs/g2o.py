"""g2o 2D pose graphs: `VERTEX_SE2 id x y theta` and `EDGE_SE2 i j dx dy dtheta I11 I12 I13 I22 I23 I33`.

The edge's information matrix is given as its upper triangle, row by row.
Other g2o lines (FIX, VERTEX_XY, EDGE_SE2_XY, ...) are counted in `ignored`.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from core.records import Pose2D, frozen_array
from drivers.logs.records import GraphEdge, GraphVertex
from drivers.logs.text import LineReader, LogFormatError, parse_floats, parse_int


class G2oReader:
    def __init__(self, path: Path, lenient: bool = False) -> None:
        self._lines = LineReader(Path(path), lenient)
        self.path = self._lines.path
        self.ignored: dict[str, int] = {}

    @property
    def skipped(self) -> int:
        return self._lines.skipped

    def messages(self) -> Iterator[GraphVertex | GraphEdge]:
        self.ignored = {}
        for line_no, text in self._lines.lines():
            if text.startswith("#"):
                continue
            tokens = text.split()
            try:
                record = self._parse(line_no, tokens)
            except LogFormatError as error:
                self._lines.reject(line_no, error.reason)
                continue
            if record is not None:
                yield record

    def _parse(self, line_no: int, tokens: list[str]) -> GraphVertex | GraphEdge | None:
        kind = tokens[0]
        if kind == "VERTEX_SE2":
            if len(tokens) != 5:
                raise LogFormatError(self.path, line_no, f"VERTEX_SE2: expected 4 fields, got {len(tokens) - 1}")
            v = parse_floats(self.path, line_no, tokens[2:], "VERTEX_SE2")
            return GraphVertex(parse_int(self.path, line_no, tokens[1], "id"), Pose2D(*map(float, v)))
        if kind == "EDGE_SE2":
            if len(tokens) != 12:
                raise LogFormatError(self.path, line_no, f"EDGE_SE2: expected 11 fields, got {len(tokens) - 1}")
            v = parse_floats(self.path, line_no, tokens[3:], "EDGE_SE2")
            a, b, c, d, e, f = (float(x) for x in v[3:])
            info = np.array([[a, b, c], [b, d, e], [c, e, f]])
            return GraphEdge(parse_int(self.path, line_no, tokens[1], "from id"),
                             parse_int(self.path, line_no, tokens[2], "to id"),
                             Pose2D(float(v[0]), float(v[1]), float(v[2])), frozen_array(info))
        self.ignored[kind] = self.ignored.get(kind, 0) + 1
        return None

    def close(self) -> None:
        self._lines.close()

    def __enter__(self) -> G2oReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
