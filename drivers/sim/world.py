"""Simulator worlds: loading and validating the TOML files in resources/worlds/.

A world is a floor plan of vertical primitives, each with a height range:
segments (walls, glass, box and pillar faces) and circles (chair and desk
legs, people). The renderer and the simulated robot read only the compiled
`World`; the file format is documented in resources/worlds/README.md.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.records import Pose2D

WORLDS_DIR = Path(__file__).resolve().parents[2] / "resources" / "worlds"
CEILING_M = 2.6
ROBOT_HEIGHT_M = 0.35  # an obstacle lower than this above the floor bumps the Create


class WorldError(ValueError):
    """A world file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True, slots=True)
class Segments:
    """Vertical rectangles standing on segments: endpoints and height ranges, one row each."""

    xy0: NDArray[np.float64]  # (n, 2)
    xy1: NDArray[np.float64]  # (n, 2)
    z_min_m: NDArray[np.float64]
    z_max_m: NDArray[np.float64]
    glass: NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class Circles:
    """Vertical cylinders: centres, radii and height ranges."""

    center: NDArray[np.float64]  # (n, 2)
    radius_m: NDArray[np.float64]
    z_min_m: NDArray[np.float64]
    z_max_m: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Person:
    """A person walking a closed polyline at constant speed; player index 1-6."""

    path_xy_m: NDArray[np.float64]  # (k, 2), closed implicitly
    speed_mps: float
    radius_m: float
    height_m: float
    player: int

    def position_at(self, t_s: float) -> tuple[float, float]:
        points = np.vstack([self.path_xy_m, self.path_xy_m[:1]])
        legs = np.hypot(*np.diff(points, axis=0).T)
        total = float(legs.sum())
        if total <= 0.0:
            return float(points[0, 0]), float(points[0, 1])
        s = (self.speed_mps * t_s) % total
        for i, leg in enumerate(legs):
            if s <= leg:
                a = s / leg if leg > 0 else 0.0
                p = points[i] + a * (points[i + 1] - points[i])
                return float(p[0]), float(p[1])
            s -= leg
        return float(points[0, 0]), float(points[0, 1])


@dataclass(frozen=True, slots=True)
class Rect:
    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float

    def contains(self, x_m: float, y_m: float) -> bool:
        return self.x_min_m <= x_m <= self.x_max_m and self.y_min_m <= y_m <= self.y_max_m


@dataclass(frozen=True, slots=True)
class World:
    name: str
    start: Pose2D
    segments: Segments
    circles: Circles
    people: tuple[Person, ...]
    cliffs: tuple[Rect, ...]
    spike_truth_xy_m: NDArray[np.float64]  # (n, 2) where spike landmarks really are
    ceiling_m: float = CEILING_M

    def collides(self, x_m: float, y_m: float, radius_m: float) -> bool:
        """Whether a robot disc at (x, y) touches anything low enough to bump."""
        low = self.segments.z_min_m < ROBOT_HEIGHT_M
        if np.any(low):
            d = _point_segment_distance(
                np.array([x_m, y_m]), self.segments.xy0[low], self.segments.xy1[low]
            )
            if np.any(d < radius_m):
                return True
        low_c = self.circles.z_min_m < ROBOT_HEIGHT_M
        if np.any(low_c):
            d = np.hypot(*(self.circles.center[low_c] - np.array([x_m, y_m])).T)
            if np.any(d < radius_m + self.circles.radius_m[low_c]):
                return True
        return False

    def cliff_at(self, x_m: float, y_m: float) -> bool:
        return any(rect.contains(x_m, y_m) for rect in self.cliffs)

    def people_at(self, t_s: float) -> tuple[tuple[float, float], ...]:
        return tuple(person.position_at(t_s) for person in self.people)


def _point_segment_distance(p: NDArray[np.float64], a: NDArray[np.float64],
                            b: NDArray[np.float64]) -> NDArray[np.float64]:
    ab = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / length2, 0.0, 1.0)
    closest = a + t[:, None] * ab
    return np.hypot(*(closest - p).T)  # type: ignore[no-any-return]


def available_worlds() -> list[str]:
    return sorted(path.stem for path in WORLDS_DIR.glob("*.toml"))


def load_world(name_or_path: str | Path) -> World:
    """Load a world by name (a file in resources/worlds/) or by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = WORLDS_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        known = ", ".join(available_worlds())
        raise WorldError(f"unknown world {str(name_or_path)!r} (known: {known})")
    try:
        tree = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise WorldError(f"{path.name}: {error}") from error
    return compile_world(tree, path.name)


class _Builder:
    """Collects primitives while a world tree is compiled."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.segments: list[tuple[float, float, float, float, float, float, bool]] = []
        self.circles: list[tuple[float, float, float, float, float]] = []
        self.spikes: list[tuple[float, float]] = []

    def fail(self, key: str, message: str) -> WorldError:
        return WorldError(f"{self.source}: {key}: {message}")

    def polyline(self, points: list[tuple[float, float]], z: tuple[float, float], glass: bool) -> None:
        for (x0, y0), (x1, y1) in zip(points, points[1:], strict=False):
            self.segments.append((x0, y0, x1, y1, z[0], z[1], glass))

    def rectangle(self, center: tuple[float, float], size: tuple[float, float], yaw_rad: float,
                  z: tuple[float, float]) -> list[tuple[float, float]]:
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        hw, hd = size[0] / 2.0, size[1] / 2.0
        corners = [
            (center[0] + c * dx - s * dy, center[1] + s * dx + c * dy)
            for dx, dy in ((-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd))
        ]
        self.polyline([*corners, corners[0]], z, glass=False)
        return corners


def compile_world(tree: dict[str, Any], source: str = "<world>") -> World:
    """Turn a parsed world file into a `World`, validating every key."""
    b = _Builder(source)
    known = {"name", "start", "wall", "glass", "pillar", "leg", "chair", "desk", "box", "person", "cliff"}
    for key in tree:
        if key not in known:
            raise b.fail(key, f"unknown key (known: {', '.join(sorted(known))})")
    start = _table(b, tree, "start")
    start_pose = Pose2D(_num(b, start, "x_m", "start"), _num(b, start, "y_m", "start"),
                        math.radians(_num(b, start, "yaw_deg", "start", 0.0)))
    for i, item in enumerate(_items(b, tree, "wall")):
        key = f"wall[{i}]"
        b.polyline(_points(b, item, "points", key), (0.0, _num(b, item, "height_m", key, CEILING_M)), False)
    for i, item in enumerate(_items(b, tree, "glass")):
        key = f"glass[{i}]"
        z = (_num(b, item, "z_min_m", key, 0.0), _num(b, item, "z_max_m", key, CEILING_M))
        b.polyline(_points(b, item, "points", key), z, True)
    for i, item in enumerate(_items(b, tree, "pillar")):
        key = f"pillar[{i}]"
        size = _positive(b, item, "size_m", key)
        corners = b.rectangle(_xy(b, item, "center", key), (size, size),
                              math.radians(_num(b, item, "yaw_deg", key, 0.0)), (0.0, CEILING_M))
        b.spikes.extend(corners)
    for i, item in enumerate(_items(b, tree, "leg")):
        key = f"leg[{i}]"
        _leg(b, _xy(b, item, "center", key), _positive(b, item, "radius_m", key, 0.015),
             _positive(b, item, "height_m", key, 0.45))
    for i, item in enumerate(_items(b, tree, "chair")):
        _furniture(b, item, f"chair[{i}]", default_size=(0.42, 0.42), default_height=0.45, leg_r=0.012)
    for i, item in enumerate(_items(b, tree, "desk")):
        _furniture(b, item, f"desk[{i}]", default_size=(1.2, 0.6), default_height=0.75, leg_r=0.025)
    for i, item in enumerate(_items(b, tree, "box")):
        key = f"box[{i}]"
        footprint = _pair(b, item, "size_m", key)
        b.rectangle(_xy(b, item, "center", key), footprint, math.radians(_num(b, item, "yaw_deg", key, 0.0)),
                    (0.0, _positive(b, item, "height_m", key)))
    people = tuple(_person(b, item, f"person[{i}]") for i, item in enumerate(_items(b, tree, "person")))
    cliffs = tuple(_cliff(b, item, f"cliff[{i}]") for i, item in enumerate(_items(b, tree, "cliff")))
    if not b.segments:
        raise b.fail("wall", "a world needs at least one wall")
    seg = np.array([s[:6] for s in b.segments], dtype=float)
    circ = np.array(b.circles, dtype=float).reshape(-1, 5)
    return World(
        name=str(tree.get("name", Path(source).stem)),
        start=start_pose,
        segments=Segments(_ro(seg[:, 0:2]), _ro(seg[:, 2:4]), _ro(seg[:, 4]), _ro(seg[:, 5]),
                          _ro(np.array([s[6] for s in b.segments], dtype=bool))),
        circles=Circles(_ro(circ[:, 0:2]), _ro(circ[:, 2]), _ro(circ[:, 3]), _ro(circ[:, 4])),
        people=people,
        cliffs=cliffs,
        spike_truth_xy_m=_ro(np.array(b.spikes, dtype=float).reshape(-1, 2)),
    )


def _ro(a: NDArray[Any]) -> NDArray[Any]:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


def _leg(b: _Builder, center: tuple[float, float], radius: float, height: float) -> None:
    b.circles.append((center[0], center[1], radius, 0.0, height))
    b.spikes.append(center)


def _furniture(b: _Builder, item: dict[str, Any], key: str, default_size: tuple[float, float],
               default_height: float, leg_r: float) -> None:
    """Four legs at the corners and a thin top, like a chair seat or a desk top."""
    center = _xy(b, item, "center", key)
    size = _pair(b, item, "size_m", key, default_size)
    height = _positive(b, item, "height_m", key, default_height)
    yaw = math.radians(_num(b, item, "yaw_deg", key, 0.0))
    inset = (size[0] - 4 * leg_r, size[1] - 4 * leg_r)
    corners = b.rectangle(center, inset, yaw, (height - 0.04, height))
    for corner in corners:
        _leg(b, corner, leg_r, height - 0.04)


def _person(b: _Builder, item: dict[str, Any], key: str) -> Person:
    player = int(_num(b, item, "player", key))
    if not 1 <= player <= 6:
        raise b.fail(f"{key}.player", "player index must be 1-6 (the Kinect SDK's range)")
    return Person(np.array(_points(b, item, "path", key), dtype=float), _positive(b, item, "speed_mps", key, 0.6),
                  _positive(b, item, "radius_m", key, 0.2), _positive(b, item, "height_m", key, 1.75), player)


def _cliff(b: _Builder, item: dict[str, Any], key: str) -> Rect:
    lo, hi = _xy(b, item, "min", key), _xy(b, item, "max", key)
    if lo[0] >= hi[0] or lo[1] >= hi[1]:
        raise b.fail(key, "min must be below max in x and y")
    return Rect(lo[0], lo[1], hi[0], hi[1])


def _table(b: _Builder, tree: dict[str, Any], key: str) -> dict[str, Any]:
    value = tree.get(key)
    if not isinstance(value, dict):
        raise b.fail(key, "missing table")
    return value


def _items(b: _Builder, tree: dict[str, Any], key: str) -> list[dict[str, Any]]:
    value = tree.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise b.fail(key, f"expected an array of tables ([[{key}]])")
    return value


def _num(b: _Builder, item: dict[str, Any], name: str, key: str, default: float | None = None) -> float:
    value = item.get(name, default)
    if value is None:
        raise b.fail(f"{key}.{name}", "missing")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise b.fail(f"{key}.{name}", f"expected a finite number, got {value!r}")
    return float(value)


def _positive(b: _Builder, item: dict[str, Any], name: str, key: str, default: float | None = None) -> float:
    value = _num(b, item, name, key, default)
    if value <= 0.0:
        raise b.fail(f"{key}.{name}", f"expected a positive number, got {value}")
    return value


def _xy(b: _Builder, item: dict[str, Any], name: str, key: str) -> tuple[float, float]:
    return _pair(b, item, name, key)


def _pair(b: _Builder, item: dict[str, Any], name: str, key: str,
          default: tuple[float, float] | None = None) -> tuple[float, float]:
    value = item.get(name, default)
    if value is None:
        raise b.fail(f"{key}.{name}", "missing")
    if (not isinstance(value, list | tuple) or len(value) != 2
            or not all(isinstance(v, int | float) and math.isfinite(v) for v in value)):
        raise b.fail(f"{key}.{name}", f"expected [x, y] in metres, got {value!r}")
    return float(value[0]), float(value[1])


def _points(b: _Builder, item: dict[str, Any], name: str, key: str) -> list[tuple[float, float]]:
    value = item.get(name)
    if not isinstance(value, list) or len(value) < 2:
        raise b.fail(f"{key}.{name}", "expected a list of at least two [x, y] points")
    points = []
    for j, p in enumerate(value):
        if (not isinstance(p, list | tuple) or len(p) != 2
                or not all(isinstance(v, int | float) and math.isfinite(v) for v in p)):
            raise b.fail(f"{key}.{name}[{j}]", f"expected [x, y] in metres, got {p!r}")
        points.append((float(p[0]), float(p[1])))
    return points
