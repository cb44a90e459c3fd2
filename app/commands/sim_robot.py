"""`slamdesk sim-robot`: serve a simulated Create on a serial URL (and a pty) until interrupted."""

from __future__ import annotations

import argparse
import math
import sys
import threading

import numpy as np

from drivers.create.models import MODELS
from drivers.sim.create_server import SimCreateServer
from drivers.sim.kinematics import OdometryErrorProfile
from drivers.sim.world import available_worlds, load_world


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", choices=sorted(MODELS), default="create2", help="which Create to simulate")
    parser.add_argument("--world", default=None,
                        help="world name or TOML path (default: lab if present, else an empty 6 m room)")
    parser.add_argument("--pty", action="store_true", help="also serve on a pseudo-terminal (POSIX)")
    parser.add_argument("--tcp-port", type=int, default=0,
                        help="TCP port on 127.0.0.1 (default: any free one)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the odometry noise")
    parser.add_argument("--perfect-odometry", action="store_true", help="encoders without error")
    parser.add_argument("--seconds", type=float, default=None,
                        help="stop after this long (default: until Ctrl-C)")


def run(args: argparse.Namespace) -> int:
    if args.seconds is not None and not (math.isfinite(args.seconds) and args.seconds > 0):
        raise ValueError(f"--seconds must be a positive number, got {args.seconds}")
    if not 0 <= args.tcp_port <= 65535:
        raise ValueError(f"--tcp-port must be 0-65535, got {args.tcp_port}")
    world_name = args.world if args.world is not None else ("lab" if "lab" in available_worlds() else None)
    world = load_world(world_name) if world_name is not None else None
    profile = OdometryErrorProfile.perfect() if args.perfect_odometry else None
    server = SimCreateServer(world, model=args.model, rng=np.random.default_rng(args.seed), profile=profile,
                             pty=args.pty, port=args.tcp_port)
    with server:
        print(server.url)
        if server.pty_path:
            print(server.pty_path)
        print(f"simulated {args.model} in world {server.world.name!r}; "
              f"try: slamdesk drive --port {server.url} --model {args.model} --forward 1.0",
              file=sys.stderr)
        sys.stdout.flush()
        # Event.wait with no timeout still wakes for Ctrl-C on every platform in 3.11 with a timeout loop.
        done = threading.Event()
        remaining = args.seconds
        while not done.wait(0.5 if remaining is None else min(0.5, remaining)):
            if remaining is not None:
                remaining -= 0.5
                if remaining <= 0:
                    break
    return 0
