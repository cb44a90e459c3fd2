"""Serial port discovery: which ports might have a Create on them."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from serial.tools import list_ports

log = logging.getLogger(__name__)

# USB-serial bridges iRobot shipped or people commonly use: FTDI (the Create 2
# cable is an FT231X) and Prolific PL2303 / Keyspan-style cables for the Create 1.
LIKELY_VIDS = {0x0403: "FTDI", 0x067B: "Prolific", 0x06CD: "Keyspan"}


@dataclass(frozen=True, slots=True)
class PortInfo:
    device: str
    description: str
    hwid: str
    vid: int | None
    pid: int | None

    @property
    def likely_create(self) -> bool:
        return self.vid in LIKELY_VIDS


def available_ports() -> list[PortInfo]:
    """Every serial port the OS reports, likely Create cables first."""
    ports = [PortInfo(p.device, p.description or "", p.hwid or "", p.vid, p.pid)
             for p in list_ports.comports()]
    return sorted(ports, key=lambda p: (not p.likely_create, p.device))


def find_create_port() -> str | None:
    """The first port that looks like a Create cable, or None."""
    for port in available_ports():
        if port.likely_create:
            log.info("found a likely Create cable on %s (%s)", port.device, port.description)
            return port.device
    return None
