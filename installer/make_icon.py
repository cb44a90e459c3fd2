"""Draw the SlamDesk icon into resources/icons/: slamdesk.png (256), slamdesk.ico (16-256) and slamdesk.svg.

A Create robot disc seen from above, carrying a Kinect bar whose view cone looks across a
map grid with walls and spike landmarks. One list of shapes feeds both the Pillow raster
and the SVG, so the two never drift apart. Run it again after changing a shape:

    python installer/make_icon.py
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from PIL import Image, ImageDraw

ICONS_DIR = Path(__file__).resolve().parents[1] / "resources" / "icons"
CANVAS = 256
SUPERSAMPLE = 4  # draw at 1024 px and scale down: Pillow's primitives are not antialiased
ICO_SIZES = (16, 24, 32, 48, 64, 128, 256)


@dataclass(frozen=True)
class Shape:
    kind: str  # "rect" (rounded), "circle", "polygon", "line"
    points: tuple[float, ...]  # rect: x0 y0 x1 y1; circle: cx cy r; polygon/line: x y pairs
    fill: str | None = None
    outline: str | None = None
    width: float = 0.0
    radius: float = 0.0  # corner radius of a rect


def shapes() -> list[Shape]:
    navy, grid, wall, landmark = "#1b2a41", "#2f4c6e", "#7fd1ff", "#ffb347"
    out = [Shape("rect", (8, 8, 248, 248), fill=navy, radius=44)]
    for x in range(40, 240, 36):  # the occupancy-map grid
        out.append(Shape("line", (x, 20, x, 236), outline=grid, width=3))
        out.append(Shape("line", (20, x, 236, x), outline=grid, width=3))
    out.append(Shape("line", (36, 120, 36, 36, 150, 36), outline=wall, width=10))  # mapped walls
    out.append(Shape("line", (220, 70, 220, 220, 120, 220), outline=wall, width=10))
    out.append(Shape("polygon", (128, 118, 58, 30, 198, 30), fill="#5fd38d80"))  # the Kinect's view cone
    out += [Shape("circle", (x, y, 9), fill=landmark) for x, y in ((88, 60), (176, 52), (206, 150))]
    out.append(Shape("circle", (128, 156, 66), fill="#e9edf1", outline="#8d99a6", width=6))  # the Create
    out.append(Shape("circle", (128, 200, 9), fill="#8d99a6"))  # its caster / power button
    out.append(Shape("rect", (78, 106, 178, 132), fill="#1c1c1c", radius=9))  # the Kinect bar
    out += [Shape("circle", (x, 119, 6), fill=c) for x, c in ((100, "#6b7785"), (128, "#e04b3a"), (156, "#6b7785"))]
    return out


def _pairs(points: tuple[float, ...], scale: float) -> list[tuple[float, float]]:
    return [(points[i] * scale, points[i + 1] * scale) for i in range(0, len(points), 2)]


def _rgba(colour: str | None) -> tuple[int, int, int, int] | None:
    if colour is None:
        return None
    h = colour.lstrip("#")
    alpha = int(h[6:8], 16) if len(h) == 8 else 255
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), alpha


def _draw(draw: ImageDraw.ImageDraw, shape: Shape, s: float) -> None:
    fill, outline, width = _rgba(shape.fill), _rgba(shape.outline), round(shape.width * s)
    if shape.kind == "rect":
        draw.rounded_rectangle([p * s for p in shape.points], radius=shape.radius * s, fill=fill)
    elif shape.kind == "circle":
        cx, cy, r = (p * s for p in shape.points)
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), fill=fill, outline=outline, width=width)
    elif shape.kind == "polygon":
        draw.polygon(_pairs(shape.points, s), fill=fill)
    else:
        draw.line(_pairs(shape.points, s), fill=outline, width=width, joint="curve")


def render(size: int) -> Image.Image:
    """The icon at `size` pixels square, with a transparent outside."""
    big = CANVAS * SUPERSAMPLE
    image = Image.new("RGBA", (big, big), (0, 0, 0, 0))
    for shape in shapes():
        layer = Image.new("RGBA", image.size, (0, 0, 0, 0))  # per-shape layer so alpha blends, not replaces
        _draw(ImageDraw.Draw(layer), shape, SUPERSAMPLE)
        image = Image.alpha_composite(image, layer)
    return image.resize((size, size), Image.Resampling.LANCZOS)


def _svg_paint(colour: str | None) -> str:
    if colour is None:
        return "none"
    h = colour.lstrip("#")
    if len(h) == 8:
        return f'#{h[:6]}" fill-opacity="{int(h[6:], 16) / 255:.2f}'
    return colour


def _svg_element(shape: Shape) -> str:
    p = shape.points
    if shape.kind == "rect":
        return (f'<rect x="{p[0]}" y="{p[1]}" width="{p[2] - p[0]}" height="{p[3] - p[1]}" '
                f'rx="{shape.radius}" fill="{_svg_paint(shape.fill)}"/>')
    if shape.kind == "circle":
        stroke = f' stroke="{shape.outline}" stroke-width="{shape.width}"' if shape.outline else ""
        return f'<circle cx="{p[0]}" cy="{p[1]}" r="{p[2] - shape.width / 2 if stroke else p[2]}" ' \
               f'fill="{_svg_paint(shape.fill)}"{stroke}/>'
    coords = " ".join(f"{x:g},{y:g}" for x, y in _pairs(p, 1.0))
    if shape.kind == "polygon":
        return f'<polygon points="{coords}" fill="{_svg_paint(shape.fill)}"/>'
    return (f'<polyline points="{coords}" fill="none" stroke="{shape.outline}" stroke-width="{shape.width}" '
            f'stroke-linecap="round" stroke-linejoin="round"/>')


def svg() -> str:
    body = "\n  ".join(_svg_element(s) for s in shapes())
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{CANVAS}" height="{CANVAS}" '
            f'viewBox="0 0 {CANVAS} {CANVAS}">\n  {body}\n</svg>\n')


def write_icons(out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    images = {size: render(size) for size in ICO_SIZES}
    png, ico, vector = out_dir / "slamdesk.png", out_dir / "slamdesk.ico", out_dir / "slamdesk.svg"
    images[256].save(png, optimize=True)
    # Each size drawn from the 1024 px master, not from the 256 px one, so 16 px stays crisp.
    images[256].save(ico, sizes=[(s, s) for s in ICO_SIZES], append_images=[images[s] for s in ICO_SIZES[:-1]])
    vector.write_text(svg(), encoding="utf-8")
    return [png, ico, vector]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ICONS_DIR, help=f"output folder (default {ICONS_DIR})")
    for path in write_icons(parser.parse_args().out):
        print(path)


if __name__ == "__main__":
    main()
