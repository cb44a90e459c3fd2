"""Map thumbnails for a contact sheet, without Qt (they are made in the worker processes).

The occupancy grid of a run (`map.pgm`), cropped to what was seen and shrunk by
keeping the darkest cell of each block, so thin walls survive; a run without a
grid (laser and landmark logs) gets its SLAM path and landmarks drawn instead.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drivers import export

SIZE = 128
UNKNOWN = 205  # map_server's grey


def thumbnail_png(run_dir: Path, size: int = SIZE) -> bytes:
    """A greyscale PNG of the run in `run_dir` (written there as thumb.png), or b"" when it has nothing to show."""
    image = thumbnail(run_dir, size)
    if image is None:
        return b""
    path = run_dir / "thumb.png"
    export.write_png(path, image)
    return path.read_bytes()


def thumbnail(run_dir: Path, size: int = SIZE) -> NDArray[np.uint8] | None:
    pgm = run_dir / "map.pgm"
    if pgm.is_file():
        return shrink(crop_known(read_pgm(pgm)), size)
    tum = run_dir / "trajectory_est.tum"
    if tum.is_file():
        return path_picture(_tum_xy(tum), _landmarks_xy(run_dir / "landmarks.csv"), size)
    return None


def read_pgm(path: Path) -> NDArray[np.uint8]:
    """A binary 8-bit PGM (P5) as written by drivers.export.write_map."""
    data = path.read_bytes()
    fields: list[bytes] = []
    pos = 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    if fields[0] != b"P5" or int(fields[3]) != 255:
        raise ValueError(f"{path}: not an 8-bit binary PGM")
    width, height = int(fields[1]), int(fields[2])
    pixels = np.frombuffer(data, dtype=np.uint8, count=width * height, offset=pos + 1)
    return pixels.reshape(height, width)


def crop_known(image: NDArray[np.uint8], margin: int = 4) -> NDArray[np.uint8]:
    """The square around every cell that is not unknown grey (the whole image if all is unknown)."""
    rows, cols = np.nonzero(image != UNKNOWN)
    if rows.size == 0:
        return image
    top, bottom, left, right = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    side = max(bottom - top, right - left) + 2 * margin
    cy, cx = (top + bottom) // 2, (left + right) // 2
    out = np.full((side, side), UNKNOWN, dtype=np.uint8)
    y0, x0 = cy - side // 2, cx - side // 2
    sy, sx = max(y0, 0), max(x0, 0)
    ey, ex = min(y0 + side, image.shape[0]), min(x0 + side, image.shape[1])
    out[sy - y0:ey - y0, sx - x0:ex - x0] = image[sy:ey, sx:ex]
    return out


def shrink(image: NDArray[np.uint8], size: int) -> NDArray[np.uint8]:
    """To size x size: blocks take their darkest cell going down, nearest cell going up."""
    side = max(image.shape)
    square = np.full((side, side), UNKNOWN, dtype=np.uint8)
    square[:image.shape[0], :image.shape[1]] = image
    block = max(1, math.ceil(side / size))
    padded_side = block * math.ceil(side / block)
    padded = np.full((padded_side, padded_side), UNKNOWN, dtype=np.uint8)
    padded[:side, :side] = square
    n = padded_side // block
    pooled = padded.reshape(n, block, n, block).min(axis=(1, 3))
    index = (np.arange(size) * n) // size
    return np.ascontiguousarray(pooled[np.ix_(index, index)])


def path_picture(path_xy: NDArray[np.float64], landmarks_xy: NDArray[np.float64], size: int) -> NDArray[np.uint8]:
    """White picture with the path in dark grey and landmarks as black dots, equal scale on both axes."""
    image = np.full((size, size), 255, dtype=np.uint8)
    points = np.vstack([path_xy.reshape(-1, 2), landmarks_xy.reshape(-1, 2)])
    if points.size == 0:
        return image
    lo, hi = points.min(axis=0), points.max(axis=0)
    scale = (size - 9) / max(float(np.max(hi - lo)), 1e-6)
    centre = (lo + hi) / 2.0

    def pixels(xy: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        col = np.round((xy[:, 0] - centre[0]) * scale + size / 2).astype(np.intp).clip(0, size - 1)
        row = np.round(size / 2 - (xy[:, 1] - centre[1]) * scale).astype(np.intp).clip(0, size - 1)
        return row, col

    if len(path_xy) > 1:
        t = np.linspace(0.0, 1.0, 8)[:, None, None]
        dense = (path_xy[:-1] * (1 - t) + path_xy[1:] * t).reshape(-1, 2)
        image[pixels(dense)] = 110
    row, col = pixels(landmarks_xy.reshape(-1, 2))
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            image[(row + dy).clip(0, size - 1), (col + dx).clip(0, size - 1)] = 0
    return image


def _tum_xy(path: Path) -> NDArray[np.float64]:
    rows = [line.split()[1:3] for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
    return np.array(rows, dtype=float).reshape(-1, 2)


def _landmarks_xy(path: Path) -> NDArray[np.float64]:
    if not path.is_file():
        return np.zeros((0, 2))
    lines = path.read_text(encoding="utf-8").splitlines()[1:]
    return np.array([line.split(",")[1:3] for line in lines if line.strip()], dtype=float).reshape(-1, 2)
