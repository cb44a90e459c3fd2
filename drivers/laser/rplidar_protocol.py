"""RPLIDAR A1: request packets, response descriptors, 5-byte scan nodes and an incremental parser.

Facts (Slamtec protocol document, ../shared/reference/hardware.md):
- Requests are `A5 cmd`: 0x20 scan, 0x25 stop, 0x40 reset, 0x50 get info, 0x52 get health.
- A response starts with a 7-byte descriptor `A5 5A`, a 30-bit little-endian length with
  a 2-bit send mode on top (1 = a stream of answers), and the data type. The scan
  descriptor is `A5 5A 05 00 00 40 81`; info is 20 bytes (type 0x04), health 3 (0x06).
- A scan node is 5 bytes: byte0 bit0 S (first node of a new revolution), bit1 !S,
  bits 2-7 quality; byte1 bit0 the check bit C = 1; angle_q6 = (b1 >> 1) | (b2 << 7)
  (degrees * 64, clockwise seen from above), distance_q2 = b3 | b4 << 8 (mm * 4, 0 = no return).
- Reset reboots the device, which prints a text banner; stop has no reply.

Nodes carry no checksum: the S/!S and C bits are the only checks. The parser yields
only nodes whose check bits hold, counts the rest and resynchronises one byte on.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

SYNC = 0xA5
SYNC2 = 0x5A
CMD_SCAN = 0x20
CMD_STOP = 0x25
CMD_RESET = 0x40
CMD_GET_INFO = 0x50
CMD_GET_HEALTH = 0x52
TYPE_SCAN = 0x81
TYPE_INFO = 0x04
TYPE_HEALTH = 0x06
SEND_SINGLE = 0
SEND_MULTI = 1
NODE_BYTES = 5
DESCRIPTOR_BYTES = 7
HEALTH_STATUS = {0: "good", 1: "warning", 2: "error"}
_KNOWN_SINGLE = {TYPE_INFO: 20, TYPE_HEALTH: 3}
MAX_BUFFER_BYTES = 8192


def request(cmd: int) -> bytes:
    """A request without payload (all that the A1's scan, stop, reset, info and health need)."""
    return bytes([SYNC, cmd])


SCAN = request(CMD_SCAN)
STOP = request(CMD_STOP)
RESET = request(CMD_RESET)
GET_INFO = request(CMD_GET_INFO)
GET_HEALTH = request(CMD_GET_HEALTH)


def descriptor(length: int, send_mode: int, data_type: int) -> bytes:
    if not 0 <= length < 1 << 30 or send_mode not in (0, 1, 2, 3) or not 0 <= data_type <= 255:
        raise ValueError(f"bad descriptor: length {length}, mode {send_mode}, type {data_type}")
    return bytes([SYNC, SYNC2]) + struct.pack("<I", length | send_mode << 30) + bytes([data_type])


SCAN_DESCRIPTOR = descriptor(5, SEND_MULTI, TYPE_SCAN)
INFO_DESCRIPTOR = descriptor(20, SEND_SINGLE, TYPE_INFO)
HEALTH_DESCRIPTOR = descriptor(3, SEND_SINGLE, TYPE_HEALTH)


@dataclass(frozen=True, slots=True)
class Descriptor:
    length: int
    send_mode: int
    data_type: int


@dataclass(frozen=True, slots=True)
class Node:
    """One measurement: clockwise angle in degrees, distance in mm (0 = no return)."""

    new_scan: bool
    quality: int
    angle_deg: float
    distance_mm: float
    raw: bytes

    @property
    def checks_hold(self) -> bool:
        return node_checks_hold(self.raw)


@dataclass(frozen=True, slots=True)
class DeviceInfo:
    model: int
    firmware: tuple[int, int]  # (major, minor)
    hardware: int
    serial_number: str


@dataclass(frozen=True, slots=True)
class Health:
    status: str  # good, warning, error
    error_code: int


Message = Descriptor | Node | DeviceInfo | Health


def node_checks_hold(raw: bytes) -> bool:
    return len(raw) == NODE_BYTES and ((raw[0] ^ (raw[0] >> 1)) & 1) == 1 and (raw[1] & 1) == 1


def encode_node(new_scan: bool, quality: int, angle_deg: float, distance_mm: float) -> bytes:
    """The 5 bytes of a node (angle wrapped into [0, 360), quality 0-63)."""
    angle_q6 = round((angle_deg % 360.0) * 64.0) % (360 * 64)
    distance_q2 = min(max(round(distance_mm * 4.0), 0), 0xFFFF)
    flag = 0b01 if new_scan else 0b10
    return bytes([(min(max(quality, 0), 63) << 2) | flag, ((angle_q6 & 0x7F) << 1) | 1, angle_q6 >> 7,
                  distance_q2 & 0xFF, distance_q2 >> 8])


def decode_node(raw: bytes) -> Node:
    angle_q6 = (raw[1] >> 1) | (raw[2] << 7)
    return Node(bool(raw[0] & 1), raw[0] >> 2, angle_q6 / 64.0, (raw[3] | raw[4] << 8) / 4.0, bytes(raw))


def encode_info(info: DeviceInfo) -> bytes:
    serial = bytes.fromhex(info.serial_number.ljust(32, "0")[:32])
    return bytes([info.model, info.firmware[1], info.firmware[0], info.hardware]) + serial


def encode_health(health: Health) -> bytes:
    code = {v: k for k, v in HEALTH_STATUS.items()}[health.status]
    return bytes([code]) + struct.pack("<H", health.error_code)


class RplidarParser:
    """Bytes in any split -> descriptors, info, health and scan nodes; never raises."""

    def __init__(self) -> None:
        self._buffer = bytearray()
        self._single: Descriptor | None = None  # waiting for this single response's payload
        self._streaming = False  # after a scan descriptor: 5-byte nodes follow
        self.bad_nodes = 0
        self.skipped_bytes = 0
        self.nodes = 0

    def reset(self) -> None:
        self._buffer.clear()
        self._single = None
        self._streaming = False

    def feed(self, data: bytes) -> list[Message]:
        buf = self._buffer
        buf += data
        out: list[Message] = []
        while True:
            message, used = self._next(buf)
            if used == 0:
                break
            del buf[:used]
            if message is not None:
                out.append(message)
        if len(buf) > MAX_BUFFER_BYTES:
            self.skipped_bytes += len(buf)
            buf.clear()
        return out

    def _next(self, buf: bytearray) -> tuple[Message | None, int]:
        """The next message and how many bytes it used; (None, 0) when more bytes are needed."""
        if self._single is not None:
            need = self._single.length
            if len(buf) < need:
                return None, 0
            message = _single_payload(self._single, bytes(buf[:need]))
            self._single = None
            return message, need
        if buf[:1] == bytes([SYNC]) and (len(buf) < 2 or buf[1] == SYNC2):
            if len(buf) < DESCRIPTOR_BYTES:
                return None, 0
            return self._descriptor(buf), DESCRIPTOR_BYTES
        if self._streaming:
            if len(buf) < NODE_BYTES:
                return None, 0
            raw = bytes(buf[:NODE_BYTES])
            if node_checks_hold(raw):
                self.nodes += 1
                return decode_node(raw), NODE_BYTES
            self.bad_nodes += 1
            return None, 1  # resynchronise one byte on
        return self._skip() if buf else (None, 0)

    def _skip(self) -> tuple[None, int]:
        self.skipped_bytes += 1
        return None, 1

    def _descriptor(self, buf: bytearray) -> Descriptor:
        word = struct.unpack_from("<I", buf, 2)[0]
        found = Descriptor(word & 0x3FFFFFFF, word >> 30, buf[6])
        is_scan = found.data_type == TYPE_SCAN and found.length == NODE_BYTES and found.send_mode == SEND_MULTI
        self._streaming = is_scan
        self._single = found if _KNOWN_SINGLE.get(found.data_type) == found.length else None
        return found


def _single_payload(desc: Descriptor, payload: bytes) -> Message:
    if desc.data_type == TYPE_INFO:
        return DeviceInfo(payload[0], (payload[2], payload[1]), payload[3], payload[4:20].hex().upper())
    status = HEALTH_STATUS.get(payload[0], f"unknown ({payload[0]})")
    return Health(status, struct.unpack_from("<H", payload, 1)[0])
