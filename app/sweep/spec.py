"""SPEC.toml for `slamdesk sweep`: inputs x backends x parameter settings, validated before anything runs.

    [sweep]
    backends = ["ekf", "ekf-spikes"]      # default ["ekf"]
    metric = "ate_rmse_m.slam"            # what the heatmap shows and "best" means
    goal = "min"                          # or "max"
    params = "base.toml"                  # optional base parameters (relative to this file)

    [[inputs]]                            # simulator scenarios, one run per seed
    kind = "sim"
    world = "lab"
    drive = "loop"
    seconds = 3
    seeds = [1, 2]

    [[inputs]]                            # recorded sessions (a glob is fine)
    kind = "session"
    path = "sessions/*.mcap"

    [[inputs]]                            # public dataset logs, with the options of `slamdesk log`
    kind = "log"
    path = "intel.clf"
    max_steps = 200

    [grid]                                # every combination ...
    spikes.slope_diff_rad = [0.6, 1.0, 1.4]
    association.cap_m = { lo = 0.1, hi = 0.5, num = 3 }

    # ... or [random] with samples = N, seed = S and {lo, hi} ranges / lists of choices.

Any mistake is a ValueError starting with the spec file and naming the key.
"""

from __future__ import annotations

import glob
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.sweep import space
from app.sweep.space import Axis, Setting
from core.params import SlamParams, load_params

SWEEP_KEYS = {"backends", "metric", "goal", "params"}
INPUT_KEYS = {
    "sim": {"kind", "world", "drive", "seconds", "seeds", "seed"},
    "session": {"kind", "path", "start"},
    "log": {"kind", "path", "format", "robot", "association", "max_steps", "fov_deg", "range_m", "lenient"},
}


@dataclass(frozen=True, slots=True)
class SimInput:
    world: str
    drive: str
    seconds: float
    seed: int
    kind: str = "sim"

    @property
    def label(self) -> str:
        return f"sim:{self.world}/{self.drive}/{self.seconds:g}s/seed{self.seed}"


@dataclass(frozen=True, slots=True)
class FileInput:
    """A session or a dataset log, by absolute path; `options` are the command's own (`max_steps`, ...)."""

    kind: str  # "session" | "log"
    path: str
    options: tuple[tuple[str, object], ...] = ()

    @property
    def label(self) -> str:
        return f"{self.kind}:{Path(self.path).name}"


Input = SimInput | FileInput


@dataclass(frozen=True, slots=True)
class SweepSpec:
    path: Path
    inputs: tuple[Input, ...]
    backends: tuple[str, ...]
    axes: tuple[Axis, ...]
    settings: tuple[Setting, ...]
    base_params: Path | None = None
    metric: str = "ate_rmse_m.slam"
    goal: str = "min"
    mode: str = "grid"

    @property
    def runs(self) -> int:
        return len(self.inputs) * len(self.backends) * len(self.settings)


def load_spec(path: Path) -> SweepSpec:
    try:
        tree = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: {error}") from None
    try:
        return parse_spec(tree, path)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def parse_spec(tree: dict[str, Any], path: Path) -> SweepSpec:
    """The spec from its TOML tree; `path` places relative file names. Errors name the key (not the file)."""
    _only(tree, {"sweep", "inputs", "grid", "random"}, "")
    head = tree.get("sweep", {})
    _only(head, SWEEP_KEYS, "sweep.")
    base_dir = path.parent
    base_params = _file(base_dir, head["params"], "sweep.params") if "params" in head else None
    base = load_params(base_params) if base_params is not None else SlamParams()
    inputs = tuple(i for n, raw in enumerate(_list(tree.get("inputs"), "inputs")) for i in _inputs(raw, n, base_dir))
    backends = tuple(_strings(head.get("backends", ["ekf"]), "sweep.backends"))
    _check_backends(backends, inputs)
    axes, settings, mode = _parameters(tree)
    space.check_settings(settings, base, "grid" if mode == "grid" else "random")
    metric = head.get("metric", "ate_rmse_m.slam")
    if not isinstance(metric, str) or not metric:
        raise ValueError(f"sweep.metric: expected a metric name such as ate_rmse_m.slam, got {metric!r}")
    goal = head.get("goal", "min")
    if goal not in ("min", "max"):
        raise ValueError(f"sweep.goal: expected 'min' or 'max', got {goal!r}")
    spec = SweepSpec(path, inputs, backends, axes, tuple(settings), base_params, metric, goal, mode)
    if spec.runs > space.MAX_RUNS:
        raise ValueError(f"{spec.runs} runs; at most {space.MAX_RUNS} in one sweep")
    return spec


def _parameters(tree: dict[str, Any]) -> tuple[tuple[Axis, ...], list[Setting], str]:
    if "grid" in tree and "random" in tree:
        raise ValueError("random: give either [grid] or [random], not both")
    if "random" in tree:
        table = dict(tree["random"])
        samples, seed = table.pop("samples", None), table.pop("seed", 0)
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= space.MAX_RUNS:
            raise ValueError(f"random.samples: expected a whole number from 1 to {space.MAX_RUNS}, got {samples!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise ValueError(f"random.seed: expected a whole number, got {seed!r}")
        names = space.flatten_names(table)
        settings = space.random_settings(names, samples, seed, "random")
        axes = tuple(Axis(n, tuple(dict(s)[n] for s in settings)) for n in names)
        return axes, settings, "random"
    grid = space.flatten_names(tree.get("grid", {}))
    axes = tuple(space.grid_axis(name, raw, f"grid.{name}") for name, raw in grid.items())
    return axes, space.grid_settings(axes), "grid"


def _inputs(raw: object, n: int, base_dir: Path) -> list[Input]:
    where = f"inputs[{n}]"
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: expected a table")
    kind = raw.get("kind")
    if kind not in INPUT_KEYS:
        raise ValueError(f"{where}.kind: expected one of {', '.join(INPUT_KEYS)}, got {kind!r}")
    _only(raw, INPUT_KEYS[kind], f"{where}.")
    if kind == "sim":
        return list(_sim_inputs(raw, where))
    options = tuple((k, v) for k, v in raw.items() if k not in ("kind", "path"))
    return [FileInput(kind, str(p), options) for p in _paths(base_dir, raw.get("path"), f"{where}.path")]


def _sim_inputs(raw: dict[str, Any], where: str) -> list[SimInput]:
    from drivers.sim.drive_script import load_drive
    from drivers.sim.world import load_world

    world, drive = raw.get("world", "lab"), raw.get("drive", "loop")
    try:
        load_drive(drive, load_world(world).name)
    except (ValueError, OSError) as error:
        raise ValueError(f"{where}: {error}") from None
    seconds = raw.get("seconds", 5.0)
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not (math.isfinite(seconds)
                                                                                 and 0 < seconds <= 86400):
        raise ValueError(f"{where}.seconds: expected a positive number of simulated seconds, got {seconds!r}")
    seeds = raw.get("seeds", [raw.get("seed", 1)])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and not isinstance(s, bool)
                                                           for s in seeds):
        raise ValueError(f"{where}.seeds: expected a non-empty list of whole numbers, got {seeds!r}")
    return [SimInput(str(world), str(drive), float(seconds), s) for s in dict.fromkeys(seeds)]


def _paths(base_dir: Path, raw: object, where: str) -> list[Path]:
    if not isinstance(raw, str) or not raw:
        raise ValueError(f"{where}: expected a file name, got {raw!r}")
    pattern = Path(raw) if Path(raw).is_absolute() else base_dir / raw
    if any(c in raw for c in "*?["):
        found = sorted(Path(p).resolve() for p in glob.glob(str(pattern)))
        if not found:
            raise ValueError(f"{where}: no file matches {raw!r}")
        return found
    return [_file(base_dir, raw, where)]


def _file(base_dir: Path, raw: object, where: str) -> Path:
    if not isinstance(raw, str) or not raw:
        raise ValueError(f"{where}: expected a file name, got {raw!r}")
    path = (Path(raw) if Path(raw).is_absolute() else base_dir / raw).resolve()
    if not path.exists():
        raise ValueError(f"{where}: {raw!r} not found ({path})")
    return path


def _check_backends(backends: tuple[str, ...], inputs: tuple[Input, ...]) -> None:
    """Each backend must serve every kind of input in the spec (the log command has its own list)."""
    from app.headless import BACKENDS

    if not backends:
        raise ValueError("sweep.backends: an empty list")
    known: set[str] = set(BACKENDS)
    if any(i.kind == "log" for i in inputs):
        from app.commands.log import LOG_BACKENDS

        known = set(LOG_BACKENDS) if all(i.kind == "log" for i in inputs) else known & set(LOG_BACKENDS)
    for b in backends:
        if b not in known:
            raise ValueError(f"sweep.backends: unknown backend {b!r} (known: {', '.join(sorted(known))})")


def _only(table: object, allowed: set[str], prefix: str) -> None:
    if not isinstance(table, dict):
        raise ValueError(f"{prefix.rstrip('.') or 'spec'}: expected a table")
    for key in table:
        if key not in allowed:
            raise ValueError(f"{prefix}{key}: unknown key (known: {', '.join(sorted(allowed))})")


def _list(raw: object, where: str) -> list[Any]:
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{where}: expected at least one [[inputs]] table")
    return raw


def _strings(raw: object, where: str) -> list[str]:
    if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
        raise ValueError(f"{where}: expected a list of names, got {raw!r}")
    return list(dict.fromkeys(raw))
