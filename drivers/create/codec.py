"""Pure Open Interface codec: commands to bytes, sensor bytes to integers.

This is the only place where the Create's millimetres, degrees and byte
layout exist; everything else in SlamDesk speaks SI. All multi-byte values are
two's complement (or unsigned, per packet), high byte first.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from enum import IntEnum

from drivers.create.packets import SINGLE_PACKETS, is_known, members, packet_size

STREAM_HEADER = 19
MAX_WHEEL_SPEED_MM_S = 500
MAX_RADIUS_MM = 2000
RADIUS_STRAIGHT = 0x8000  # the spec also accepts 0x7FFF
RADIUS_STRAIGHT_ALT = 0x7FFF
RADIUS_SPIN_CW = -1
RADIUS_SPIN_CCW = 1


class Opcode(IntEnum):
    RESET = 7          # Create 2: prints an ASCII banner
    START = 128        # to Passive
    BAUD = 129
    CONTROL = 130      # Create 1: same as Safe
    SAFE = 131
    FULL = 132
    DRIVE = 137
    LEDS = 139
    SONG = 140
    PLAY = 141
    SENSORS = 142
    DRIVE_DIRECT = 145
    STREAM = 148
    QUERY_LIST = 149
    PAUSE_RESUME_STREAM = 150
    STOP = 173         # Create 2: to Off


class OIMode(IntEnum):
    OFF = 0
    PASSIVE = 1
    SAFE = 2
    FULL = 3


BAUD_CODES = {57600: 10, 115200: 11}


def start() -> bytes:
    return bytes([Opcode.START])


def safe() -> bytes:
    return bytes([Opcode.SAFE])


def full() -> bytes:
    return bytes([Opcode.FULL])


def stop() -> bytes:
    """Create 2 Stop (to Off). Send Start again before anything else."""
    return bytes([Opcode.STOP])


def reset() -> bytes:
    return bytes([Opcode.RESET])


def baud(rate: int) -> bytes:
    if rate not in BAUD_CODES:
        raise ValueError(f"unsupported baud rate {rate} (supported: {sorted(BAUD_CODES)})")
    return bytes([Opcode.BAUD, BAUD_CODES[rate]])


def _check_speed(name: str, value_mm_s: int) -> None:
    if not -MAX_WHEEL_SPEED_MM_S <= value_mm_s <= MAX_WHEEL_SPEED_MM_S:
        raise ValueError(f"{name} {value_mm_s} mm/s outside -500..500")


def drive(velocity_mm_s: int, radius_mm: int) -> bytes:
    """Drive [137][vel][radius]; radius is -2000..2000 or a special value.

    Specials: RADIUS_STRAIGHT (0x8000) or 0x7FFF, RADIUS_SPIN_CW (-1),
    RADIUS_SPIN_CCW (1). Positive radius turns left.
    """
    _check_speed("velocity", velocity_mm_s)
    special = radius_mm in (RADIUS_STRAIGHT, RADIUS_STRAIGHT_ALT)
    if not special and not -MAX_RADIUS_MM <= radius_mm <= MAX_RADIUS_MM:
        raise ValueError(f"radius {radius_mm} mm outside -2000..2000 and not a special value")
    return struct.pack(">BhH", Opcode.DRIVE, velocity_mm_s, radius_mm & 0xFFFF)


def drive_direct(*, left_mm_s: int, right_mm_s: int) -> bytes:
    """Drive Direct: the RIGHT wheel goes first on the wire."""
    _check_speed("left wheel", left_mm_s)
    _check_speed("right wheel", right_mm_s)
    return struct.pack(">Bhh", Opcode.DRIVE_DIRECT, right_mm_s, left_mm_s)


def wheel_speeds_mm_s(v_mps: float, omega_radps: float, wheelbase_m: float,
                      max_mm_s: int = MAX_WHEEL_SPEED_MM_S) -> tuple[int, int]:
    """(left, right) wheel speeds for a body twist, scaled down together to keep the curvature."""
    if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
        raise ValueError(f"non-finite twist v={v_mps} omega={omega_radps}")
    half = 0.5 * omega_radps * wheelbase_m
    left, right = (v_mps - half) * 1000.0, (v_mps + half) * 1000.0
    peak = max(abs(left), abs(right))
    if peak > max_mm_s:
        left, right = left * max_mm_s / peak, right * max_mm_s / peak
    return round(left), round(right)


def leds(bits: int, power_color: int, power_intensity: int) -> bytes:
    checks = (("LED bits", bits), ("power colour", power_color), ("power intensity", power_intensity))
    for name, value in checks:
        if not 0 <= value <= 255:
            raise ValueError(f"{name} {value} outside 0..255")
    return bytes([Opcode.LEDS, bits, power_color, power_intensity])


def _check_ids(packet_ids: Sequence[int]) -> None:
    for packet_id in packet_ids:
        if not is_known(packet_id):
            raise ValueError(f"unknown sensor packet id {packet_id}")


def sensors(packet_id: int) -> bytes:
    _check_ids([packet_id])
    return bytes([Opcode.SENSORS, packet_id])


def query_list(packet_ids: Sequence[int]) -> bytes:
    _check_ids(packet_ids)
    return bytes([Opcode.QUERY_LIST, len(packet_ids), *packet_ids])


def stream(packet_ids: Sequence[int]) -> bytes:
    """Start streaming these packets every 15 ms (an empty list stops the stream)."""
    _check_ids(packet_ids)
    return bytes([Opcode.STREAM, len(packet_ids), *packet_ids])


def pause_resume_stream(resume: bool) -> bytes:
    return bytes([Opcode.PAUSE_RESUME_STREAM, 1 if resume else 0])


# --- sensor data ---------------------------------------------------------

def decode_value(packet_id: int, data: bytes) -> int:
    """One single packet's data bytes as an integer with the packet's signedness."""
    spec = SINGLE_PACKETS.get(packet_id)
    if spec is None:
        raise ValueError(f"not a single sensor packet: {packet_id}")
    if len(data) != spec.size:
        raise ValueError(f"packet {packet_id} needs {spec.size} bytes, got {len(data)}")
    return int.from_bytes(data, "big", signed=spec.signed)


def encode_value(packet_id: int, value: int) -> bytes:
    """A single packet's value as its data bytes (used by the simulator); saturates."""
    spec = SINGLE_PACKETS[packet_id]
    bits = 8 * spec.size
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if spec.signed else (0, (1 << bits) - 1)
    return int(min(max(value, low), high)).to_bytes(spec.size, "big", signed=spec.signed)


def decode_packets(packet_ids: Sequence[int], data: bytes) -> dict[int, int]:
    """A Sensors or Query List reply (data only, no ids) as {single packet id: value}."""
    expected = sum(packet_size(p) for p in packet_ids)
    if len(data) != expected:
        raise ValueError(f"reply for packets {list(packet_ids)} needs {expected} bytes, got {len(data)}")
    values: dict[int, int] = {}
    offset = 0
    for packet_id in packet_ids:
        for member in members(packet_id):
            size = SINGLE_PACKETS[member].size
            values[member] = decode_value(member, data[offset:offset + size])
            offset += size
    return values


def encode_packets(packet_ids: Sequence[int], values: dict[int, int]) -> bytes:
    """The reply bytes for a Sensors / Query List request."""
    return b"".join(encode_value(m, values.get(m, 0)) for p in packet_ids for m in members(p))


def stream_checksum(body: bytes, header_in_checksum: bool = True) -> int:
    """The checksum byte making the low byte of the frame's sum zero.

    `body` is everything after the header up to the checksum. The Create 2 spec
    and libcreate include the header 19 in the sum; the Create 1 spec's prose
    and example leave it out.
    """
    total = sum(body) + (STREAM_HEADER if header_in_checksum else 0)
    return (-total) & 0xFF


def encode_stream_frame(packet_ids: Sequence[int], values: dict[int, int],
                        header_in_checksum: bool = True) -> bytes:
    """[19][N][id][data]...[checksum] for the listed packet ids (groups allowed)."""
    payload = b"".join(bytes([p]) + encode_packets([p], values) for p in packet_ids)
    body = bytes([len(payload)]) + payload
    return bytes([STREAM_HEADER]) + body + bytes([stream_checksum(body, header_in_checksum)])
