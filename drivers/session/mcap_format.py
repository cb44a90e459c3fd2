"""The MCAP container at the byte level: opcodes, record framing, and the chunk compressor.

MCAP (https://mcap.dev/spec) is a sequence of records `opcode u8 | length u64 | body`
between two magic strings. This module knows only that framing; which topics
and messages a session holds lives in `topics` and `messages`.
"""

from __future__ import annotations

import struct
import sys
from collections.abc import Mapping

if sys.version_info >= (3, 14):
    from compression import zstd
else:  # the backport rosbags itself uses for MCAP chunks
    from backports import zstd

MAGIC = b"\x89MCAP0\r\n"
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"

OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_STATISTICS = 0x0B
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

RECORD_HEAD = struct.Struct("<BQ")  # opcode, body length
FOOTER_LENGTH = RECORD_HEAD.size + 20 + len(MAGIC)  # footer body: summary_start u64, summary_offset u64, crc u32
CHUNK_HEAD = struct.Struct("<QQQI")  # message_start_time, message_end_time, uncompressed_size, uncompressed_crc
MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
U16 = struct.Struct("<H")
U32 = struct.Struct("<I")
U64 = struct.Struct("<Q")


def record(opcode: int, body: bytes) -> bytes:
    return RECORD_HEAD.pack(opcode, len(body)) + body


def string(text: str) -> bytes:
    data = text.encode("utf-8")
    return U32.pack(len(data)) + data


def prefixed(data: bytes) -> bytes:
    return U32.pack(len(data)) + data


def string_map(values: Mapping[str, str]) -> bytes:
    return prefixed(b"".join(string(k) + string(v) for k, v in sorted(values.items())))


class Cursor:
    """Reads MCAP primitives from a bytes-like body; running past the end is a ValueError."""

    def __init__(self, data: bytes | memoryview, offset: int = 0) -> None:
        self.data = memoryview(data)
        self.offset = offset

    def take(self, size: int) -> memoryview:
        end = self.offset + size
        if size < 0 or end > len(self.data):
            raise ValueError(f"record field runs past its record ({size} bytes at {self.offset})")
        view = self.data[self.offset:end]
        self.offset = end
        return view

    def u16(self) -> int:
        return int(U16.unpack(self.take(2))[0])

    def u32(self) -> int:
        return int(U32.unpack(self.take(4))[0])

    def u64(self) -> int:
        return int(U64.unpack(self.take(8))[0])

    def string(self) -> str:
        return bytes(self.take(self.u32())).decode("utf-8")

    def bytes32(self) -> bytes:
        return bytes(self.take(self.u32()))

    def bytes64(self) -> memoryview:
        return self.take(self.u64())


def compress(data: bytes, level: int) -> bytes:
    """zstd with its content checksum (XXH64), which the decompressor checks at a fraction of a CRC32's cost."""
    options = {int(zstd.CompressionParameter.compression_level): level, int(zstd.CompressionParameter.checksum_flag): 1}
    return zstd.compress(data, options=options)


def decompress(data: bytes | memoryview, compression: str, size: int) -> bytes:
    """A chunk's records; raises ValueError for an unknown codec or a size that does not match."""
    if compression == "":
        raw = bytes(data)
    elif compression == "zstd":
        try:
            raw = zstd.decompress(bytes(data))
        except zstd.ZstdError as error:
            raise ValueError(f"zstd: {error}") from error
    elif compression == "lz4":
        import lz4.frame  # rosbags' other chunk codec; only foreign files use it

        try:
            raw = lz4.frame.decompress(bytes(data))
        except RuntimeError as error:
            raise ValueError(f"lz4: {error}") from error
    else:
        raise ValueError(f"unsupported chunk compression {compression!r}")
    if len(raw) != size:
        raise ValueError(f"chunk holds {len(raw)} bytes, its header says {size}")
    return raw
