"""Drawing into numpy RGB arrays: a 5x7 pixel font, a viridis-like colour scale, an RGB PNG writer.

The sweep's pictures are made in the command-line process and in the window
alike, so they use no Qt and no plotting library. drivers.export.write_png
writes greyscale only; `write_rgb_png` is its colour counterpart.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

Image = NDArray[np.uint8]  # (height, width, 3)
Colour = tuple[int, int, int]

# 5x7 glyphs, rows separated by '/'; lower case is drawn as upper case (except x).
_GLYPHS = {
    "0": ".###./#...#/#..##/#.#.#/##..#/#...#/.###.", "1": "..#../.##../..#../..#../..#../..#../.###.",
    "2": ".###./#...#/....#/...#./..#../.#.../#####", "3": "#####/...#./..#../...#./....#/#...#/.###.",
    "4": "...#./..##./.#.#./#..#./#####/...#./...#.", "5": "#####/#..../####./....#/....#/#...#/.###.",
    "6": "..##./.#.../#..../####./#...#/#...#/.###.", "7": "#####/....#/...#./..#../.#.../.#.../.#...",
    "8": ".###./#...#/#...#/.###./#...#/#...#/.###.", "9": ".###./#...#/#...#/.####/....#/...#./.##..",
    "A": ".###./#...#/#...#/#####/#...#/#...#/#...#", "B": "####./#...#/#...#/####./#...#/#...#/####.",
    "C": ".###./#...#/#..../#..../#..../#...#/.###.", "D": "###../#..#./#...#/#...#/#...#/#..#./###..",
    "E": "#####/#..../#..../####./#..../#..../#####", "F": "#####/#..../#..../####./#..../#..../#....",
    "G": ".###./#...#/#..../#.###/#...#/#...#/.####", "H": "#...#/#...#/#...#/#####/#...#/#...#/#...#",
    "I": ".###./..#../..#../..#../..#../..#../.###.", "J": "..###/...#./...#./...#./...#./#..#./.##..",
    "K": "#...#/#..#./#.#../##.../#.#../#..#./#...#", "L": "#..../#..../#..../#..../#..../#..../#####",
    "M": "#...#/##.##/#.#.#/#.#.#/#...#/#...#/#...#", "N": "#...#/#...#/##..#/#.#.#/#..##/#...#/#...#",
    "O": ".###./#...#/#...#/#...#/#...#/#...#/.###.", "P": "####./#...#/#...#/####./#..../#..../#....",
    "Q": ".###./#...#/#...#/#...#/#.#.#/#..#./.##.#", "R": "####./#...#/#...#/####./#.#../#..#./#...#",
    "S": ".####/#..../#..../.###./....#/....#/####.", "T": "#####/..#../..#../..#../..#../..#../..#..",
    "U": "#...#/#...#/#...#/#...#/#...#/#...#/.###.", "V": "#...#/#...#/#...#/#...#/#...#/.#.#./..#..",
    "W": "#...#/#...#/#...#/#.#.#/#.#.#/#.#.#/.#.#.", "X": "#...#/#...#/.#.#./..#../.#.#./#...#/#...#",
    "Y": "#...#/#...#/.#.#./..#../..#../..#../..#..", "Z": "#####/....#/...#./..#../.#.../#..../#####",
    ".": "...../...../...../...../...../.##../.##..", ",": "...../...../...../...../.##../..#../.#...",
    "-": "...../...../...../.###./...../...../.....", "_": "...../...../...../...../...../...../#####",
    ":": "...../.##../.##../...../.##../.##../.....", ";": "...../.##../.##../...../.##../..#../.#...",
    "=": "...../...../#####/...../#####/...../.....",
    "(": "...#./..#../.#.../.#.../.#.../..#../...#.", ")": ".#.../..#../...#./...#./...#./..#../.#...",
    "/": "...../....#/...#./..#../.#.../#..../.....", "+": "...../..#../..#../#####/..#../..#../.....",
    "%": "##.../##..#/...#./..#../.#.../#..##/...##", "[": ".###./.#.../.#.../.#.../.#.../.#.../.###.",
    "]": ".###./...#./...#./...#./...#./...#./.###.", "<": "...#./..#../.#.../#..../.#.../..#../...#.",
    ">": ".#.../..#../...#./....#/...#./..#../.#...", "#": ".#.#./.#.#./#####/.#.#./#####/.#.#./.#.#.",
    "*": "...../..#../#.#.#/.###./#.#.#/..#../.....", "'": "..#../..#../.#.../...../...../...../.....",
    "?": ".###./#...#/....#/...#./..#../...../..#..", "!": "..#../..#../..#../..#../..#../...../..#..",
    "x": "...../...../#...#/.#.#./..#../.#.#./#...#", " ": "...../...../...../...../...../...../.....",
}
GLYPH_W, GLYPH_H, ADVANCE = 5, 7, 6
WHITE: Colour = (255, 255, 255)
BLACK: Colour = (0, 0, 0)
GREY: Colour = (150, 150, 150)
_MASKS = {ch: np.array([[c == "#" for c in row] for row in rows.split("/")], dtype=bool)
          for ch, rows in _GLYPHS.items()}
_VIRIDIS = np.array([(68, 1, 84), (72, 40, 120), (62, 74, 137), (49, 104, 142), (38, 130, 142), (31, 158, 137),
                     (53, 183, 121), (110, 206, 88), (181, 222, 43), (253, 231, 37)], dtype=float)


def canvas(height: int, width: int, colour: Colour = WHITE) -> Image:
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = colour
    return image


def text_width(text: str, scale: int = 1) -> int:
    return max(0, len(text) * ADVANCE - 1) * scale


def draw_text(image: Image, x: int, y: int, text: str, colour: Colour = BLACK, scale: int = 1) -> None:
    """Text with its top-left corner at (x, y), clipped to the image; unknown characters draw as '?'."""
    for i, ch in enumerate(text):
        mask = _MASKS.get(ch, _MASKS.get(ch.upper(), _MASKS["?"]))
        if scale > 1:
            mask = np.kron(mask, np.ones((scale, scale), dtype=bool))
        x0 = x + i * ADVANCE * scale
        _paint(image, x0, y, mask, colour)


def draw_text_centred(image: Image, cx: int, y: int, text: str, colour: Colour = BLACK, scale: int = 1) -> None:
    draw_text(image, cx - text_width(text, scale) // 2, y, text, colour, scale)


def fit_text(text: str, width_px: int, scale: int = 1) -> str:
    """The text shortened with a '..' so it fits `width_px`."""
    chars = max(1, (width_px + 1) // (ADVANCE * scale))
    return text if len(text) <= chars else text[:max(1, chars - 2)] + ".."


def _paint(image: Image, x: int, y: int, mask: NDArray[np.bool_], colour: Colour) -> None:
    h, w = mask.shape
    ys, xs = max(0, y), max(0, x)
    ye, xe = min(image.shape[0], y + h), min(image.shape[1], x + w)
    if ye <= ys or xe <= xs:
        return
    region = image[ys:ye, xs:xe]
    region[mask[ys - y:ye - y, xs - x:xe - x]] = colour


def fill(image: Image, x: int, y: int, w: int, h: int, colour: Colour) -> None:
    image[max(0, y):max(0, y + h), max(0, x):max(0, x + w)] = colour


def frame(image: Image, x: int, y: int, w: int, h: int, colour: Colour, thickness: int = 2) -> None:
    fill(image, x, y, w, thickness, colour)
    fill(image, x, y + h - thickness, w, thickness, colour)
    fill(image, x, y, thickness, h, colour)
    fill(image, x + w - thickness, y, thickness, h, colour)


def colour_of(t: float) -> Colour:
    """Viridis-like: 0 dark purple, 1 yellow."""
    t = min(1.0, max(0.0, t)) * (len(_VIRIDIS) - 1)
    i = min(int(t), len(_VIRIDIS) - 2)
    c = _VIRIDIS[i] + (_VIRIDIS[i + 1] - _VIRIDIS[i]) * (t - i)
    return int(c[0]), int(c[1]), int(c[2])


def ink_on(background: Colour) -> Colour:
    """Black or white text, whichever reads on the background."""
    luminance = 0.299 * background[0] + 0.587 * background[1] + 0.114 * background[2]
    return BLACK if luminance > 140 else WHITE


def grey_to_rgb(grey: NDArray[np.uint8]) -> Image:
    return np.repeat(grey[:, :, None], 3, axis=2)


def decode_grey_png(data: bytes) -> NDArray[np.uint8] | None:
    """Read back an 8-bit greyscale PNG as written by drivers.export.write_png (filter 0 rows only)."""
    if not data.startswith(b"\x89PNG\r\n\x1a\n"):
        return None
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour_type = struct.unpack(">IIBB", body[:10])
            if depth != 8 or colour_type != 0:
                return None
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    rows = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, width + 1)
    if np.any(rows[:, 0] != 0):
        return None
    return np.ascontiguousarray(rows[:, 1:])


def write_rgb_png(path: Path, image: Image) -> None:
    """An 8-bit RGB PNG, row 0 at the top."""
    height, width, _ = image.shape
    rows = np.hstack([np.zeros((height, 1), dtype=np.uint8), np.ascontiguousarray(image).reshape(height, -1)])

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8 bits, RGB, no interlace
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6))
                     + chunk(b"IEND", b""))
