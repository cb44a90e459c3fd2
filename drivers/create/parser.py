"""Stream frame parser: a resynchronising state machine over the OI byte stream.

A frame is [19][N][id1][data...][id2][data...][checksum]. The parser hunts for
the header, checks N, the checksum and the packet layout, and on any failure
restarts the hunt one byte after the failed header, so garbage, a cut frame or
ASCII text (the Create 2 prints banners) never costs the next good frame.

With `layouts` (the packet id lists the driver asked for) a frame must match
one of them exactly; that makes a false frame in noise about as likely as a
48-bit coincidence. Without layouts any well-formed frame of known packets is
accepted.
"""

from __future__ import annotations

import logging
import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from drivers.create.codec import STREAM_HEADER
from drivers.create.packets import SINGLE_PACKETS, members, packet_size

log = logging.getLogger(__name__)

_FORMAT = {(1, False): "B", (1, True): "b", (2, False): "H", (2, True): "h"}


@dataclass(frozen=True, slots=True)
class StreamFrame:
    """One checked frame: the ids as listed and every single packet's value."""

    packet_ids: tuple[int, ...]
    values: Mapping[int, int]
    raw: bytes

    def __contains__(self, packet_id: object) -> bool:
        return packet_id in self.values

    def get(self, packet_id: int, default: int | None = None) -> int | None:
        return self.values.get(packet_id, default)


@dataclass(frozen=True, slots=True)
class _Layout:
    """A packet id list compiled to one struct format for a single unpack call."""

    packet_ids: tuple[int, ...]
    length: int
    unpacker: struct.Struct
    id_slots: tuple[int, ...]  # where each listed id sits in the unpacked tuple
    value_slots: tuple[tuple[int, int], ...]  # (single packet id, slot)


def _compile(packet_ids: Sequence[int]) -> _Layout:
    fmt = ">"
    id_slots: list[int] = []
    value_slots: list[tuple[int, int]] = []
    slot = 0
    for packet_id in packet_ids:
        fmt += "B"
        id_slots.append(slot)
        slot += 1
        for member in members(packet_id):
            spec = SINGLE_PACKETS[member]
            fmt += _FORMAT[(spec.size, spec.signed)]
            value_slots.append((member, slot))
            slot += 1
    length = len(packet_ids) + sum(packet_size(p) for p in packet_ids)
    return _Layout(tuple(packet_ids), length, struct.Struct(fmt), tuple(id_slots), tuple(value_slots))


class StreamParser:
    """Feed it bytes in any chunking; it returns the complete, checked frames."""

    def __init__(self, layouts: Iterable[Sequence[int]] | None = None,
                 header_in_checksum: bool = True) -> None:
        self.header_in_checksum = header_in_checksum
        self._buffer = bytearray()
        self._layouts: dict[int, list[_Layout]] | None = None
        self.set_layouts(layouts)
        self.frames = 0
        self.corrupt_frames = 0   # header and length looked right, checksum or layout did not
        self.skipped_bytes = 0    # bytes outside any good frame (noise, text, broken frames)

    def set_layouts(self, layouts: Iterable[Sequence[int]] | None) -> None:
        if layouts is None:
            self._layouts = None
            return
        by_length: dict[int, list[_Layout]] = {}
        for ids in layouts:
            layout = _compile(ids)
            if layout.length > 255:
                raise ValueError(f"stream layout {list(ids)} needs {layout.length} bytes; a frame holds 255")
            by_length.setdefault(layout.length, []).append(layout)
        self._layouts = by_length

    def reset(self) -> None:
        """Forget partial input (after a reconnect)."""
        self._buffer.clear()

    def feed(self, data: bytes) -> list[StreamFrame]:
        buf = self._buffer
        buf += data
        frames: list[StreamFrame] = []
        n = len(buf)
        pos = 0
        layouts = self._layouts
        checksum_bias = 0 if self.header_in_checksum else STREAM_HEADER
        while True:
            i = buf.find(STREAM_HEADER, pos)
            if i < 0:
                self.skipped_bytes += n - pos
                pos = n
                break
            self.skipped_bytes += i - pos
            if i + 1 >= n:
                pos = i
                break
            length = buf[i + 1]
            candidates = layouts.get(length) if layouts is not None else None
            if (layouts is not None and candidates is None) or length < 2:
                # Not a frame start: a 19 inside noise or data.
                self.skipped_bytes += 1
                pos = i + 1
                continue
            end = i + 3 + length
            if end > n:
                pos = i  # wait for the rest
                break
            frame = None
            if (sum(buf[i:end]) - checksum_bias) & 0xFF == 0:
                if candidates is None:
                    frame = self._decode_generic(buf, i, end)
                else:
                    frame = _decode_layouts(candidates, buf, i, end)
            if frame is None:
                self.corrupt_frames += 1
                self.skipped_bytes += 1
                pos = i + 1
                continue
            frames.append(frame)
            self.frames += 1
            pos = end
        del buf[:pos]
        return frames

    @staticmethod
    def _decode_generic(buf: bytearray, start: int, end: int) -> StreamFrame | None:
        offset, stop = start + 2, end - 1
        ids: list[int] = []
        values: dict[int, int] = {}
        while offset < stop:
            packet_id = buf[offset]
            offset += 1
            try:
                parts = members(packet_id)
            except ValueError:
                return None
            for member in parts:
                spec = SINGLE_PACKETS[member]
                if offset + spec.size > stop:
                    return None
                values[member] = int.from_bytes(buf[offset:offset + spec.size], "big", signed=spec.signed)
                offset += spec.size
            ids.append(packet_id)
        return StreamFrame(tuple(ids), MappingProxyType(values), bytes(buf[start:end]))


def _decode_layouts(candidates: list[_Layout], buf: bytearray, start: int, end: int) -> StreamFrame | None:
    for layout in candidates:
        fields = layout.unpacker.unpack_from(buf, start + 2)
        if all(fields[slot] == pid for slot, pid in zip(layout.id_slots, layout.packet_ids, strict=True)):
            values = {pid: fields[slot] for pid, slot in layout.value_slots}
            return StreamFrame(layout.packet_ids, MappingProxyType(values), bytes(buf[start:end]))
    return None
