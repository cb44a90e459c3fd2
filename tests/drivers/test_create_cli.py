"""`slamdesk drive` and `slamdesk sim-robot` end to end, and serial port discovery."""

import json
import subprocess
import sys
import types

import numpy as np
import pytest

from app.cli import main
from drivers.create import ports
from drivers.sim.create_server import SimCreateServer
from drivers.sim.kinematics import OdometryErrorProfile


def test_drive_prints_the_measured_odometry_as_one_json_line(capsys: pytest.CaptureFixture[str]) -> None:
    with SimCreateServer(model="create2", rng=np.random.default_rng(0),
                         profile=OdometryErrorProfile.perfect()) as server:
        assert main(["drive", "--port", server.url, "--model", "create2", "--forward", "0.3",
                     "--speed", "0.4"]) == 0
        truth = server.body.pose
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["odometry"]["dx_m"] == pytest.approx(truth.x_m, abs=0.002)
    assert result["oi_mode"] == "SAFE" and result["hazards"] == "none"


def test_drive_in_process_simulator_rotates(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["drive", "--port", "sim", "--model", "create1", "--rotate", "-45", "--turn-rate", "90"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["odometry"]["dyaw_deg"] < -30 and result["sim_truth"]["yaw_deg"] < -30


@pytest.mark.parametrize("argv", [
    ["drive", "--port", "sim", "--forward", "nan"],
    ["drive", "--port", "sim", "--rotate", "90", "--turn-rate", "0"],
    ["drive", "--port", "socket://127.0.0.1:1", "--forward", "1"],
])
def test_drive_bad_input_is_one_line_and_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("slamdesk: error:")


def test_sim_robot_prints_its_url_first() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "app.cli", "sim-robot", "--model", "create1",
                             "--seconds", "5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("socket://127.0.0.1:")
        assert main(["drive", "--port", url, "--model", "create1", "--forward", "0.1"]) == 0
    finally:
        proc.terminate()
        proc.wait(timeout=5)


def test_port_discovery_puts_likely_create_cables_first(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = [types.SimpleNamespace(device="/dev/ttyS0", description="ttyS0", hwid="n/a", vid=None, pid=None),
            types.SimpleNamespace(device="/dev/ttyUSB0", description="FT231X USB UART",
                                  hwid="USB VID:PID=0403:6015", vid=0x0403, pid=0x6015)]
    monkeypatch.setattr(ports.list_ports, "comports", lambda: fake)
    found = ports.available_ports()
    assert [p.device for p in found] == ["/dev/ttyUSB0", "/dev/ttyS0"]
    assert ports.find_create_port() == "/dev/ttyUSB0"
    monkeypatch.setattr(ports.list_ports, "comports", lambda: fake[:1])
    assert ports.find_create_port() is None
