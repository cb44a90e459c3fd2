"""`slamdesk --kinect K --port P --laser L --laser-port Q`: the window's hardware options, checked before it opens."""

from __future__ import annotations

import argparse

import pytest

from app.commands.window import add_arguments, hardware_choice


def options(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def test_no_hardware_options_open_the_simulated_lab() -> None:
    assert hardware_choice(options()) is None


def test_a_laser_beside_the_kinect_reaches_the_connect_choice() -> None:
    choice = hardware_choice(options("--kinect", "openni2", "--port", "/dev/ttyUSB0", "--model", "create1",
                                     "--laser", "urg", "--laser-port", "/dev/ttyACM0"))
    assert choice is not None
    assert (choice.kind, choice.port, choice.model, choice.kinect) == ("hardware", "/dev/ttyUSB0", "create1", "openni2")
    assert (choice.laser, choice.laser_port) == ("urg", "/dev/ttyACM0")


def test_without_a_laser_the_choice_has_none() -> None:
    choice = hardware_choice(options("--kinect", "freenect", "--port", "COM3", "--laser-port", "COM4"))
    assert choice is not None and (choice.laser, choice.laser_port) == ("none", "")


@pytest.mark.parametrize(("argv", "says"), [
    (("--kinect", "freenect"), "needs --port"),
    (("--kinect", "freenect", "--port", "COM3", "--laser", "rplidar"), "needs --laser-port"),
    (("--port", "COM3"), "add --kinect"),
    (("--laser", "urg", "--laser-port", "COM4"), "add --kinect"),
])
def test_incomplete_hardware_options_say_what_is_missing(argv: tuple[str, ...], says: str) -> None:
    with pytest.raises(ValueError, match=says):
        hardware_choice(options(*argv))
