"""Hokuyo SCIP 2.0: the character encoding, line checksums, commands and an incremental reply parser.

Facts (URG-04LX SCIP 2.0 manual, ../shared/reference/hardware.md):
- Commands are ASCII lines ending in LF. A reply is the echo of the command, a
  status line (2 characters and a checksum), data lines (each with its own
  checksum character) and an empty line: every reply ends with LF LF.
- Checksum of a line: (sum of its bytes & 0x3F) + 0x30, appended as one character.
  For the `key:value;` lines of VV/PP/II the sum covers the bytes before the ';'.
- Values: 6 bits per character + 0x30; 2 characters ("CB" = 1234), 3 characters
  ("1Dh" = 5432) and 4 for the 24-bit millisecond timestamp, which wraps.
- MD/MS `MDssss eeee cc i nn` start continuous scans (3- / 2-character ranges);
  each scan is a reply with status 99, the timestamp line and the data lines,
  which split the encoded ranges every 64 characters (a value may straddle two lines).

The parser never raises on garbage: a block that does not parse, or any line whose
checksum is wrong, is counted in `corrupt_replies` and dropped whole.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.records import frozen_array

LF = b"\n"
STATUS_OK = "00"
STATUS_SCAN = "99"
STATUS_ALREADY = "0E"  # SCIP2.0 sent while already in SCIP 2.0 mode (also: unknown command)
TIMESTAMP_MODULUS = 1 << 24
DATA_LINE_CHARS = 64
MAX_BLOCK_BYTES = 16384  # a 1081-step MD reply is about 3.4 kB; anything much longer is garbage

_SCAN_ECHO = re.compile(rb"^(M[DS]|G[DS])(\d{4})(\d{4})(\d{2})(?:(\d)(\d{2}))?(;.*)?$")
_KNOWN = (b"SCIP2.0", b"VV", b"PP", b"II", b"BM", b"QT", b"RS", b"TM", b"SS", b"CR", b"MD", b"MS", b"GD", b"GS")


def checksum(line: bytes) -> int:
    """The SCIP check character of `line` (as a byte value)."""
    return (sum(line) & 0x3F) + 0x30


def encode(value: int, chars: int) -> bytes:
    """`value` in `chars` characters of 6 bits + 0x30, most significant first."""
    if not 0 <= value < 1 << (6 * chars):
        raise ValueError(f"{value} does not fit in {chars} SCIP characters")
    return bytes(((value >> (6 * (chars - 1 - i))) & 0x3F) + 0x30 for i in range(chars))


def decode(text: bytes) -> int:
    """The integer in a 2-, 3- or 4-character SCIP field."""
    value = 0
    for byte in text:
        value = (value << 6) | ((byte - 0x30) & 0x3F)
    return value


def decode_array(data: bytes, chars: int) -> NDArray[np.int64]:
    """Every `chars`-character value in `data` (its length must be a multiple of `chars`)."""
    raw = np.frombuffer(data, dtype=np.uint8).astype(np.int64) - 0x30
    raw = raw.reshape(-1, chars) & 0x3F
    value = raw[:, 0]
    for i in range(1, chars):
        value = (value << 6) | raw[:, i]
    return value  # type: ignore[no-any-return]


def with_checksum(line: bytes) -> bytes:
    return line + bytes([checksum(line)])


def encode_data_lines(payload: bytes) -> bytes:
    """Split encoded values into 64-character lines, each with its checksum and LF (as the sensor sends)."""
    out = bytearray()
    for i in range(0, len(payload), DATA_LINE_CHARS):
        out += with_checksum(payload[i:i + DATA_LINE_CHARS]) + LF
    return bytes(out)


def info_line(key: str, value: str) -> bytes:
    """One `KEY:value;sum` line of VV/PP/II."""
    body = f"{key}:{value}".encode("ascii")
    return body + b";" + bytes([checksum(body)]) + LF


def status_line(status: str) -> bytes:
    return with_checksum(status.encode("ascii")) + LF


# --- commands -------------------------------------------------------------------------------------
def md_command(start_step: int, end_step: int, cluster: int = 1, interval: int = 0, scans: int = 0,
               three_char: bool = True) -> bytes:
    """MD (3-character) or MS (2-character) continuous scans; scans=0 means until QT."""
    if not (0 <= start_step <= end_step <= 9999 and 0 <= cluster <= 99 and 0 <= interval <= 9
            and 0 <= scans <= 99):
        raise ValueError(f"bad MD request: steps {start_step}-{end_step}, cluster {cluster}, "
                         f"interval {interval}, scans {scans}")
    name = "MD" if three_char else "MS"
    return f"{name}{start_step:04d}{end_step:04d}{cluster:02d}{interval:d}{scans:02d}\n".encode("ascii")


SCIP2 = b"SCIP2.0\n"
VV = b"VV\n"
PP = b"PP\n"
QT = b"QT\n"
BM = b"BM\n"
RS = b"RS\n"


# --- replies --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Reply:
    """A non-scan reply: the echoed command, its status and its checked `key: value` lines."""

    echo: bytes
    status: str
    info: tuple[tuple[str, str], ...] = ()

    def as_dict(self) -> dict[str, str]:
        return dict(self.info)


@dataclass(frozen=True, slots=True)
class ScanReply:
    """One MD/MS/GD/GS scan: raw range values (mm or error codes 0-19) from start_step in steps of cluster."""

    echo: bytes
    status: str
    start_step: int
    end_step: int
    cluster: int
    timestamp_ms: int  # the sensor's raw 24-bit counter
    values: NDArray[np.int64]


Message = Reply | ScanReply


class ScipParser:
    """Bytes in any split -> complete replies; counts and drops every block that fails a check."""

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.corrupt_replies = 0
        self.replies = 0

    def reset(self) -> None:
        self._buffer.clear()

    def feed(self, data: bytes) -> list[Message]:
        buf = self._buffer
        buf += data
        out: list[Message] = []
        while True:
            end = buf.find(b"\n\n")
            if end < 0:
                if len(buf) > MAX_BLOCK_BYTES:
                    del buf[: len(buf) - MAX_BLOCK_BYTES // 2]
                    self.corrupt_replies += 1
                break
            block = bytes(buf[:end])
            del buf[: end + 2]
            message = parse_block(block) if 0 < len(block) <= MAX_BLOCK_BYTES else None
            if message is None:
                if block.strip(b"\r\n"):
                    self.corrupt_replies += 1
                continue
            self.replies += 1
            out.append(message)
        return out


def parse_block(block: bytes) -> Message | None:
    """One reply without its final LF LF, or None if any part of it fails a check."""
    lines = block.replace(b"\r", b"").split(LF)
    # Garbage may precede the echo: start at the first line that reads as a command and a valid status.
    for i in range(len(lines) - 1):
        status = _status(lines[i + 1])
        if status is not None and _echo(lines[i]) is not None:
            return _parse_lines(_echo(lines[i]) or b"", status, lines[i + 2:])
    return None


def _echo(line: bytes) -> bytes | None:
    """The command in an echo line; garbage glued in front of it (no LF in between) is cut off."""
    for name in _KNOWN:
        at = line.find(name)
        if at >= 0:
            return line[at:]
    return None


def _status(line: bytes) -> str | None:
    if len(line) == 3 and line[2] == checksum(line[:2]):
        return line[:2].decode("ascii", "replace")
    if len(line) == 2 and line == b"00":  # some firmwares send a bare 00 to SCIP2.0 (no checksum)
        return "00"
    return None


def _parse_lines(echo: bytes, status: str, body: list[bytes]) -> Message | None:
    match = _SCAN_ECHO.match(echo)
    if match is not None and status in (STATUS_SCAN, STATUS_OK) and body:
        return _parse_scan(echo, status, match, body)
    if match is not None and status == STATUS_SCAN:
        return None  # status 99 always carries a scan: its data was cut short (a corrupt byte read as LF LF)
    info: list[tuple[str, str]] = []
    for line in body:
        parsed = _info(line)
        if parsed is None:
            return None
        info.append(parsed)
    return Reply(echo, status, tuple(info))


def _info(line: bytes) -> tuple[str, str] | None:
    semi = line.rfind(b";")
    if semi < 1 or semi != len(line) - 2:
        return None
    body, check = line[:semi], line[-1]
    # The manual's sum covers the bytes before ';'; accept a firmware that also sums the ';'.
    if check not in (checksum(body), checksum(line[:-1])):
        return None
    key, sep, value = body.partition(b":")
    if not sep:
        return None
    return key.decode("ascii", "replace"), value.decode("ascii", "replace")


def _parse_scan(echo: bytes, status: str, match: re.Match[bytes], body: list[bytes]) -> ScanReply | None:
    stamp_line, data_lines = body[0], body[1:]
    if len(stamp_line) != 5 or stamp_line[4] != checksum(stamp_line[:4]):
        return None
    payload = bytearray()
    for line in data_lines:
        if len(line) < 2 or len(line) > DATA_LINE_CHARS + 1 or line[-1] != checksum(line[:-1]):
            return None
        payload += line[:-1]
    start, end, cluster = int(match[2]), int(match[3]), max(1, int(match[4]))
    chars = 3 if match[1] in (b"MD", b"GD") else 2
    expected = (end - start) // cluster + 1 if end >= start else 0
    if len(payload) != chars * expected:
        return None
    values = frozen_array(decode_array(bytes(payload), chars)) if expected else frozen_array(np.zeros(0, np.int64))
    return ScanReply(echo, status, start, end, cluster, decode(stamp_line[:4]), values)


class TimestampUnwrapper:
    """The sensor's 24-bit millisecond counter as a monotonic count (one wrap per ~4.66 hours)."""

    def __init__(self) -> None:
        self._last: int | None = None
        self._wraps = 0

    def unwrap(self, raw_ms: int) -> int:
        raw_ms %= TIMESTAMP_MODULUS
        if self._last is not None and raw_ms < self._last and self._last - raw_ms > TIMESTAMP_MODULUS // 2:
            self._wraps += 1
        self._last = raw_ms
        return self._wraps * TIMESTAMP_MODULUS + raw_ms
