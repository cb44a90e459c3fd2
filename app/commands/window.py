"""`slamdesk` without a command: the operator window on the simulated lab.

`--screenshot FILE.png --seconds N` runs the simulator for N simulated seconds
(driving the loop script), renders the window offscreen and exits: a quick
visual check that needs no display.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from app.window.connect_dialog import ConnectChoice
    from app.window.log_options import LogOptions

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default=None,
                        help="simulated world to open (default: the last one, or lab)")
    parser.add_argument("--seed", type=int, default=None, help="simulator noise seed")
    parser.add_argument("--params", type=Path, default=None, help="parameter TOML file to start with")
    parser.add_argument("--screenshot", type=Path, default=None, metavar="FILE.png",
                        help="run headless, save an image of the window and exit")
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds before --screenshot")
    parser.add_argument("--drive", default="loop", help="drive script used for --screenshot")
    parser.add_argument("--tick-ms", type=int, default=33, help="worker tick interval in ms (33 = 30 Hz)")
    parser.add_argument("--kinect", choices=("sim", "freenect", "openni2"), default="sim",
                        help="camera backend: the simulator (default) or a real Kinect v1 with --port")
    parser.add_argument("--port", default=None, help="the Create's serial port or pyserial URL (COM3, /dev/ttyUSB0)")
    parser.add_argument("--model", choices=("create1", "create2"), default="create2", help="the Create's model")
    parser.add_argument("--laser", choices=("none", "urg", "rplidar"), default="none",
                        help="a laser scanner beside the Kinect (Hokuyo URG or RPLIDAR A1), with --laser-port")
    parser.add_argument("--laser-port", default="", help="the laser's serial port or pyserial URL")
    parser.add_argument("--session", type=Path, default=None, metavar="FILE.mcap",
                        help="open a recorded session for replay (what double-clicking a .mcap file does)")
    parser.add_argument("--log", type=Path, default=None, metavar="PATH",
                        help="open a log for replay: a laser log (CARMEN .clf/.clf.bz2, Mines .dat, DP-SLAM .log) or "
                             "a landmark log folder (MRCLAM, Victoria Park)")
    parser.add_argument("--robot", type=int, default=None, help="--log MRCLAM folder: robot number N (RobotN_*.dat)")
    parser.add_argument("--association", default=None, choices=("ids", "ours"),
                        help="--log landmark log: the dataset's ids or our association (default: ids when it has them)")
    parser.add_argument("--lenient", action="store_true", help="--log: skip and count malformed lines")
    parser.add_argument("--fov-deg", type=float, default=None, help="--log laser log: keep beams within +-F/2")
    parser.add_argument("--range-m", default=None, metavar="A:B", help="--log laser log: readings outside A..B invalid")


def run(args: argparse.Namespace) -> int:
    if args.screenshot is not None:
        if args.log is not None or args.session is not None:
            raise ValueError("--screenshot renders the simulated lab; it cannot be combined with --log or --session")
        if not math.isfinite(args.seconds) or args.seconds <= 0:
            raise ValueError(f"--seconds: expected a positive number, got {args.seconds}")
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform == "win32":
            os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication

    from app.window import dialogs
    from app.window.connect_dialog import ConnectChoice
    from core.params import SlamParams, load_params

    params = load_params(args.params) if args.params else SlamParams()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setOrganizationName(dialogs.ORGANISATION)
    app.setApplicationName(dialogs.APPLICATION)
    from app.window.icon import app_icon

    QApplication.setWindowIcon(app_icon())  # title bar and taskbar; the bundle's .exe carries the same icon
    if args.screenshot is not None:
        return _screenshot(args, params)
    from app.window.main_window import MainWindow

    log_options = _log_options(args)  # bad options fail here, before a window opens
    hardware = hardware_choice(args)
    window = MainWindow(QSettings(), params, args.tick_ms)
    if args.session is not None:
        if not args.session.is_file():
            raise ValueError(f"{args.session}: no such session file")
        window.open_session(args.session)  # a session (.mcap) replays as one; anything else is read as a log
    elif args.log is not None:
        window.log_replay.open_log(args.log, log_options)
    elif hardware is not None:
        window.connect_source(hardware)
    else:
        last = window.last_choice()
        window.connect_source(ConnectChoice("sim", args.world or last.world,
                                            last.seed if args.seed is None else args.seed))
    window.show()
    return int(app.exec())


def hardware_choice(args: argparse.Namespace) -> ConnectChoice | None:
    """The robot, Kinect and laser the options name (None for the simulated lab); a ValueError says what is missing."""
    from app.window.connect_dialog import ConnectChoice

    if args.kinect == "sim":
        if args.port or args.laser != "none":
            raise ValueError("--port and --laser drive real hardware: add --kinect freenect or --kinect openni2")
        return None
    if not args.port:
        raise ValueError(f"--kinect {args.kinect} needs --port (the Create's serial port)")
    if args.laser != "none" and not args.laser_port:
        raise ValueError(f"--laser {args.laser} needs --laser-port (the laser's serial port)")
    return ConnectChoice("hardware", port=args.port, model=args.model, kinect=args.kinect, laser=args.laser,
                         laser_port=args.laser_port if args.laser != "none" else "")


def _log_options(args: argparse.Namespace) -> LogOptions | None:
    """`--log`'s options, checked against the log (a ValueError with the reason); None without --log."""
    from app.window.log_options import check, parse_options, probe

    given = [name for name in ("robot", "association", "fov_deg", "range_m") if getattr(args, name) is not None]
    if args.lenient:
        given.append("lenient")
    if args.log is None:
        if given:
            raise ValueError(f"--{given[0].replace('_', '-')}: only with --log PATH")
        return None
    if args.session is not None:
        raise ValueError("--session and --log: open one recording at a time")
    fov = "" if args.fov_deg is None else repr(args.fov_deg)
    options = parse_options(args.robot, args.association, args.lenient, fov, args.range_m or "")
    check(args.log, probe(args.log), options)
    return options


def _screenshot(args: argparse.Namespace, params: object) -> int:
    from app.window.screenshot import render_after

    if sys.platform == "win32" or os.environ.get("QT_QPA_PLATFORM") != "offscreen":
        log.info("rendering with the %s platform", os.environ.get("QT_QPA_PLATFORM", "default"))
    with tempfile.TemporaryDirectory() as scratch:  # never touch the operator's saved settings
        ok, reason = render_after(Path(scratch), args.screenshot, args.seconds, args.world or "lab",
                                  args.seed if args.seed is not None else 1, args.drive, params)
    if not ok:
        print(f"slamdesk: screenshot failed: {reason}", file=sys.stderr)
        return 1
    print(f"saved {args.screenshot}")
    return 0
