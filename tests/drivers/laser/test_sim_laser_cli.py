"""`slamdesk sim-laser`: a standalone simulated scanner that the real sources can open."""

from __future__ import annotations

import subprocess
import sys

import pytest

from app.cli import main
from drivers.laser import RplidarLaser, UrgLaser


@pytest.mark.parametrize(("model", "source", "beams"), [("urg", UrgLaser, 769), ("rplidar", RplidarLaser, 360)])
def test_sim_laser_serves_a_scanner_the_source_can_read(model: str, source: type, beams: int) -> None:
    process = subprocess.Popen([sys.executable, "-m", "app.cli", "sim-laser", "--model", model, "--seconds", "20"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout is not None
        url = process.stdout.readline().strip()
        assert url.startswith("socket://127.0.0.1:")
        with source(url) as laser:
            assert len(laser.read(2.0).ranges_m) == beams
    finally:
        process.terminate()
        process.wait(timeout=5)


def test_bad_port_is_one_line_and_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim-laser", "--port", "COM3"]) == 2
    assert "socket://127.0.0.1:PORT" in capsys.readouterr().err
    assert main(["sim-laser", "--world", "no-such-world"]) == 2
