"""Drive scripts: open-loop command timelines for the simulated robot.

A script is a TOML file in resources/drives/ (format in its README.md):
top-level `speed_mps`, `turn_radps` and `repeat`, then a list of `steps`,
each one of `forward_m`, `turn_deg`, `arc` (`radius_m`, `angle_deg`) or
`wait_s`. A bad file is a DriveScriptError naming the file and the step.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DRIVES_DIR = Path(__file__).resolve().parents[2] / "resources" / "drives"


class DriveScriptError(ValueError):
    pass


@dataclass(frozen=True, slots=True)
class Segment:
    duration_s: float
    v_mps: float
    omega_radps: float


@dataclass(frozen=True, slots=True)
class DriveScript:
    name: str
    segments: tuple[Segment, ...]

    @property
    def duration_s(self) -> float:
        return sum(s.duration_s for s in self.segments)

    @property
    def path_length_m(self) -> float:
        return sum(abs(s.v_mps) * s.duration_s for s in self.segments)

    def command_at(self, t_s: float) -> tuple[float, float]:
        """(v, omega) to send at time t; (0, 0) once the script is over."""
        elapsed = 0.0
        for seg in self.segments:
            if t_s < elapsed + seg.duration_s:
                return seg.v_mps, seg.omega_radps
            elapsed += seg.duration_s
        return 0.0, 0.0


def available_drives() -> list[str]:
    return sorted(p.stem for p in DRIVES_DIR.glob("*.toml"))


def load_drive(name_or_path: str | Path, world: str | None = None) -> DriveScript:
    """A script by path, or by name: `resources/drives/<world>/<name>.toml` first, then the generic one.

    Scripts are open loop, so a world whose shape differs from the lab (the
    corridor, the bare room) ships its own versions laid out for its start.
    """
    path = Path(name_or_path)
    if not path.suffix:
        specific = DRIVES_DIR / str(world) / f"{name_or_path}.toml"
        path = specific if world and specific.is_file() else DRIVES_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise DriveScriptError(f"unknown drive script {str(name_or_path)!r} (known: {', '.join(available_drives())})")
    try:
        tree = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise DriveScriptError(f"{path.name}: {error}") from error
    return compile_drive(tree, path.name)


def compile_drive(tree: dict[str, Any], source: str = "<drive>") -> DriveScript:
    speed = _positive(tree, "speed_mps", source, 0.3)
    turn_rate = _positive(tree, "turn_radps", source, 0.6)
    repeat = tree.get("repeat", 1)
    if not isinstance(repeat, int) or isinstance(repeat, bool) or repeat < 1:
        raise DriveScriptError(f"{source}: repeat: expected a positive integer, got {repeat!r}")
    steps = tree.get("steps")
    if not isinstance(steps, list) or not steps:
        raise DriveScriptError(f"{source}: steps: expected a non-empty list of steps")
    segments = [_segment(step, f"{source}: steps[{i}]", speed, turn_rate) for i, step in enumerate(steps)]
    return DriveScript(str(tree.get("name", Path(source).stem)), tuple(segments) * repeat)


def _segment(step: object, where: str, speed: float, turn_rate: float) -> Segment:
    if not isinstance(step, dict) or len(step) != 1:
        raise DriveScriptError(f"{where}: expected one of forward_m, turn_deg, arc, wait_s")
    (kind, value), = step.items()
    if kind == "forward_m":
        d = _finite(value, f"{where}.forward_m")
        return Segment(abs(d) / speed, math.copysign(speed, d), 0.0)
    if kind == "turn_deg":
        a = math.radians(_finite(value, f"{where}.turn_deg"))
        return Segment(abs(a) / turn_rate, 0.0, math.copysign(turn_rate, a))
    if kind == "wait_s":
        w = _finite(value, f"{where}.wait_s")
        if w < 0:
            raise DriveScriptError(f"{where}.wait_s: must not be negative")
        return Segment(w, 0.0, 0.0)
    if kind == "arc":
        if not isinstance(value, dict):
            raise DriveScriptError(f"{where}.arc: expected {{radius_m = R, angle_deg = A}}")
        radius = _finite(value.get("radius_m"), f"{where}.arc.radius_m")
        angle = math.radians(_finite(value.get("angle_deg"), f"{where}.arc.angle_deg"))
        if radius <= 0:
            raise DriveScriptError(f"{where}.arc.radius_m: must be positive")
        omega = math.copysign(speed / radius, angle)
        return Segment(abs(angle) / abs(omega), speed, omega)
    raise DriveScriptError(f"{where}: unknown step {kind!r} (expected forward_m, turn_deg, arc, wait_s)")


def _finite(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise DriveScriptError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _positive(tree: dict[str, Any], key: str, source: str, default: float) -> float:
    value = _finite(tree.get(key, default), f"{source}: {key}")
    if value <= 0:
        raise DriveScriptError(f"{source}: {key}: must be positive")
    return value
