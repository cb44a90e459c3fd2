"""`slamdesk drive`: drive a Create (or the simulator) a set distance or angle; print its odometry as JSON.

The operator's first check that a robot works: it connects, enters Safe mode,
moves by the robot's own odometry, stops, leaves the robot in Passive and
prints one JSON line. `--port sim` starts a simulated Create in-process.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from collections.abc import Iterator

import numpy as np

from drivers.create import CreateRobot, find_create_port
from drivers.create.models import MODELS
from drivers.sim.create_server import SimCreateServer


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", required=True,
                        help="COM3, /dev/ttyUSB0, socket://127.0.0.1:PORT, 'auto' (first likely cable) "
                             "or 'sim' (an in-process simulator)")
    parser.add_argument("--model", choices=sorted(MODELS), default="create2")
    move = parser.add_mutually_exclusive_group(required=True)
    move.add_argument("--forward", type=float, metavar="M",
                      help="drive straight this many metres (negative: back)")
    move.add_argument("--rotate", type=float, metavar="DEG", help="turn in place, degrees counter-clockwise")
    parser.add_argument("--speed", type=float, default=0.2, help="forward speed in m/s (default 0.2)")
    parser.add_argument("--turn-rate", type=float, default=45.0, help="turn rate in deg/s (default 45)")
    parser.add_argument("--timeout", type=float, default=None, help="give up after this many seconds")
    parser.add_argument("--override-safety", action="store_true", help="do not stop on bumps and cliffs")


def _validate(args: argparse.Namespace) -> None:
    if args.forward is not None and not (math.isfinite(args.forward) and abs(args.forward) <= 20.0):
        raise ValueError(f"--forward must be a distance within +-20 m, got {args.forward}")
    if args.rotate is not None and not (math.isfinite(args.rotate) and abs(args.rotate) <= 3600.0):
        raise ValueError(f"--rotate must be an angle within +-3600 degrees, got {args.rotate}")
    if not 0.0 < args.speed <= 0.5:
        raise ValueError(f"--speed must be in (0, 0.5] m/s, got {args.speed}")
    if not 0.0 < args.turn_rate <= 240.0:
        raise ValueError(f"--turn-rate must be in (0, 240] deg/s, got {args.turn_rate}")
    if args.timeout is not None and not args.timeout > 0:
        raise ValueError(f"--timeout must be positive, got {args.timeout}")


@contextlib.contextmanager
def _port(args: argparse.Namespace) -> Iterator[tuple[str, SimCreateServer | None]]:
    if args.port == "sim":
        with SimCreateServer(model=args.model, rng=np.random.default_rng(0)) as server:
            yield server.url, server
        return
    if args.port == "auto":
        found = find_create_port()
        if found is None:
            raise ValueError("--port auto: no serial port looks like a Create cable (FTDI / Prolific)")
        yield found, None
        return
    yield args.port, None


def run(args: argparse.Namespace) -> int:
    _validate(args)
    with _port(args) as (port, server):
        started = time.monotonic()
        with CreateRobot(port, args.model, override_safety=args.override_safety) as robot:
            if args.forward is not None:
                moved = robot.forward(args.forward, args.speed, args.timeout)
                command = {"forward_m": args.forward}
            else:
                moved = robot.rotate(math.radians(args.rotate), math.radians(args.turn_rate), args.timeout)
                command = {"rotate_deg": args.rotate}
            status = robot.status()
        result: dict[str, object] = {
            "port": port, "model": args.model, "command": command,
            "odometry": {"dx_m": round(moved.dx_m, 4), "dy_m": round(moved.dy_m, 4),
                         "dyaw_deg": round(math.degrees(moved.dyaw_rad), 2)},
            "seconds": round(time.monotonic() - started, 2),
            "oi_mode": status.oi_mode.name if status.oi_mode is not None else None,
            "hazards": status.hazards.describe(), "battery_mv": status.battery.voltage_mv,
            "frames": status.frames_received, "corrupt_frames": status.corrupt_frames,
        }
        if server is not None:
            truth = server.body.pose
            result["sim_truth"] = {"x_m": round(truth.x_m, 4), "y_m": round(truth.y_m, 4),
                                   "yaw_deg": round(math.degrees(truth.yaw_rad), 2)}
    print(json.dumps(result))
    return 0
