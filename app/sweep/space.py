"""The parameter space of a sweep: dotted names checked against the parameter tree, grids and random samples.

A grid value is a list (`[0.6, 1.0]`) or a range (`{lo = 0.1, hi = 0.5, num = 5}` or
`{..., step = 0.1}`); a random parameter is a range (`{lo, hi}`, uniform; integers for
integer parameters) or a list to choose from. Every value is checked against the field's
metadata, so a bad name or a value outside `lo..hi` is a ValueError naming it.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from core.params import SECTIONS, SlamParams, field_specs, validate_field

RANGE_KEYS = frozenset({"lo", "hi", "num", "step"})
MAX_RUNS = 10_000
Setting = tuple[tuple[str, object], ...]  # one run's overrides, in spec order


@dataclass(frozen=True, slots=True)
class Axis:
    """One swept parameter and its values (for random sampling: the values drawn, in draw order)."""

    name: str
    values: tuple[object, ...]


def parameter_fields() -> dict[str, dataclasses.Field[Any]]:
    """Every parameter of the tree by its dotted name."""
    return {f"{section.SECTION}.{f.name}": f for section in SECTIONS for f in field_specs(section)}


def numeric_parameters() -> dict[str, dataclasses.Field[Any]]:
    return {name: f for name, f in parameter_fields().items() if "lo" in f.metadata}


def flatten_names(table: Mapping[str, Any], prefix: str = "") -> dict[str, object]:
    """`{spikes: {slope_diff_rad: [..]}}` (TOML's unquoted dotted keys) -> `{"spikes.slope_diff_rad": [..]}`."""
    out: dict[str, object] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not value.keys() <= RANGE_KEYS:
            out.update(flatten_names(value, name + "."))
        else:
            out[name] = value
    return out


def lookup(name: str, where: str) -> dataclasses.Field[Any]:
    fields = parameter_fields()
    if name not in fields:
        section = name.partition(".")[0]
        known = [n for n in fields if n.startswith(section + ".")] or sorted({n.split(".")[0] for n in fields})
        raise ValueError(f"{where}: unknown parameter (known: {', '.join(known)})")
    return fields[name]


def check_value(name: str, f: dataclasses.Field[Any], value: object, where: str) -> object:
    if isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    try:
        validate_field(name.partition(".")[0], f, value)
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None
    return value


def grid_axis(name: str, raw: object, where: str) -> Axis:
    f = lookup(name, where)
    if isinstance(raw, list):
        if not raw:
            raise ValueError(f"{where}: an empty list of values")
        values = [check_value(name, f, v, where) for v in raw]
    elif isinstance(raw, dict):
        values = [check_value(name, f, v, where) for v in _range_values(f, raw, where)]
    else:
        raise ValueError(f"{where}: expected a list of values or {{lo, hi, num}} / {{lo, hi, step}}, got {raw!r}")
    return Axis(name, tuple(dict.fromkeys(values)))


def _range_values(f: dataclasses.Field[Any], raw: dict[str, Any], where: str) -> list[object]:
    if "options" in f.metadata:
        raise ValueError(f"{where}: a choice parameter takes a list of options, not a range")
    lo, hi = _bounds(raw, where)
    if ("num" in raw) == ("step" in raw):
        raise ValueError(f"{where}: give exactly one of num and step")
    if "num" in raw:
        num = raw["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_RUNS:
            raise ValueError(f"{where}.num: expected a whole number from 1 to {MAX_RUNS}, got {num!r}")
        points = np.linspace(lo, hi, num)
    else:
        step = raw["step"]
        if isinstance(step, bool) or not isinstance(step, int | float) or not step > 0 or (hi - lo) / step > MAX_RUNS:
            raise ValueError(f"{where}.step: expected a positive step giving at most {MAX_RUNS} values, got {step!r}")
        points = np.arange(lo, hi + step * 1e-6, step)
    if isinstance(f.default, int):
        return [int(round(float(p))) for p in points]
    return [round(float(p), 10) for p in points]


def _bounds(raw: dict[str, Any], where: str) -> tuple[float, float]:
    for key in ("lo", "hi"):
        if key not in raw:
            raise ValueError(f"{where}: a range needs lo and hi")
        if isinstance(raw[key], bool) or not isinstance(raw[key], int | float):
            raise ValueError(f"{where}.{key}: expected a number, got {raw[key]!r}")
    lo, hi = float(raw["lo"]), float(raw["hi"])
    if not lo <= hi:
        raise ValueError(f"{where}: lo {lo} is above hi {hi}")
    return lo, hi


def grid_settings(axes: tuple[Axis, ...]) -> list[Setting]:
    names = [a.name for a in axes]
    return [tuple(zip(names, combo, strict=True)) for combo in itertools.product(*(a.values for a in axes))]


def random_settings(table: Mapping[str, object], samples: int, seed: int, where: str) -> list[Setting]:
    """`samples` draws from a seeded generator, parameters drawn in spec order."""
    rng = np.random.default_rng(seed)
    columns: list[tuple[str, list[object]]] = []
    for name, raw in table.items():
        columns.append((name, list(_draws(name, raw, samples, rng, f"{where}.{name}"))))
    return [tuple((name, values[i]) for name, values in columns) for i in range(samples)]


def _draws(name: str, raw: object, samples: int, rng: np.random.Generator, where: str) -> Iterator[object]:
    f = lookup(name, where)
    if isinstance(raw, list) and raw:
        options = [check_value(name, f, v, where) for v in raw]
        for index in rng.integers(0, len(options), samples):
            yield options[int(index)]
        return
    if not isinstance(raw, dict) or not raw.keys() <= {"lo", "hi"} or "options" in f.metadata:
        raise ValueError(f"{where}: expected {{lo, hi}} (uniform) or a non-empty list to choose from, got {raw!r}")
    lo, hi = _bounds(raw, where)
    check_value(name, f, int(lo) if isinstance(f.default, int) else lo, where)
    check_value(name, f, int(hi) if isinstance(f.default, int) else hi, where)
    if isinstance(f.default, int):
        yield from (int(v) for v in rng.integers(int(lo), int(hi) + 1, samples))
    else:
        yield from (min(hi, max(lo, float(f"{v:.6g}"))) for v in rng.uniform(lo, hi, samples))


def check_settings(settings: list[Setting], base: SlamParams, where: str) -> None:
    """Values that pass alone may clash together (band floor above ceiling): name the setting."""
    if len(settings) > MAX_RUNS:
        raise ValueError(f"{where}: {len(settings)} parameter settings; at most {MAX_RUNS}")
    for setting in settings:
        params = base
        try:
            for name, value in setting:
                params = params.with_value(name, value)
        except ValueError as error:
            shown = ", ".join(f"{n}={v}" for n, v in setting)
            raise ValueError(f"{where}: the setting {shown}: {error}") from None
