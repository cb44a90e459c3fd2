"""Arguments shared by the headless run commands (sim, replay, log): parameters and where to write."""

from __future__ import annotations

import argparse
from pathlib import Path

from core.params import SlamParams, load_params


def add_param_arguments(parser: argparse.ArgumentParser, base: str = "the defaults") -> None:
    parser.add_argument("--params", type=Path, default=None, help=f"parameter TOML file instead of {base}")
    parser.add_argument("--param", action="append", default=[], metavar="SECTION.NAME=VALUE",
                        help="override one parameter (repeatable), on top of --params")


def build_params(args: argparse.Namespace, base: SlamParams | None = None,
                 base_overrides: tuple[str, ...] = ()) -> SlamParams:
    """--params (or `base` with `base_overrides`), then every --param in order; bad values are ValueErrors."""
    if args.params:
        params = load_params(args.params)
    else:
        params = base or SlamParams()
        for assignment in base_overrides:
            params = params.with_override(assignment)
    for assignment in args.param:
        params = params.with_override(assignment)
    return params
