"""Reads an MCAP file chunk by chunk, from its index when it has one and by a scan when it does not.

A recording that was killed has no summary or footer: its chunks are found by
walking the records from the front, and the walk stops at the first record
that is cut off or malformed (`damage` says where and why). A file whose
summary is intact is read from its chunk index; a chunk that fails its CRC or
will not decompress there is reported by `ChunkError` when it is reached.
"""

from __future__ import annotations

import logging
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from drivers.session import mcap_format as fmt

log = logging.getLogger(__name__)


class NotMcapError(ValueError):
    """The file is not an MCAP file (or not a ROS 2 one)."""


class ChunkError(ValueError):
    """A chunk cannot be read: cut off, overwritten or malformed."""


@dataclass(frozen=True, slots=True)
class Channel:
    channel_id: int
    topic: str
    msgtype: str
    message_encoding: str


@dataclass(frozen=True, slots=True)
class ChunkRef:
    offset: int  # of the chunk record's opcode
    length: int  # of the whole record
    start_ns: int
    end_ns: int


@dataclass(frozen=True, slots=True)
class Message:
    channel: Channel
    log_time_ns: int
    data: memoryview


class McapReader:
    def __init__(self, path: Path) -> None:
        self.path = path
        self._file: BinaryIO = path.open("rb")
        try:
            self.size = path.stat().st_size
            self.library = self._read_header()
            self.data_start = self._file.tell()
            self._schemas: dict[int, str] = {}
            self.channels: dict[int, Channel] = {}
            self.chunks: list[ChunkRef] = []
            self.message_counts: dict[int, int] | None = None  # per channel, from the statistics
            self.damage: str | None = None
            self.indexed = self._read_summary()
            if not self.indexed:
                self._scan()
        except BaseException:
            self._file.close()
            raise

    def close(self) -> None:
        self._file.close()

    # --- opening ---------------------------------------------------------------------------------
    def _read_header(self) -> str:
        head = self._file.read(len(fmt.MAGIC) + fmt.RECORD_HEAD.size)
        if not head:
            raise NotMcapError(f"{self.path}: the file is empty")
        if head[:len(fmt.MAGIC)] != fmt.MAGIC:
            raise NotMcapError(f"{self.path}: not an MCAP file (it does not start with the MCAP magic bytes)")
        if len(head) < len(fmt.MAGIC) + fmt.RECORD_HEAD.size:
            raise NotMcapError(f"{self.path}: the file ends inside the MCAP header")
        opcode, length = fmt.RECORD_HEAD.unpack(head[len(fmt.MAGIC):])
        body = self._file.read(length) if opcode == fmt.OP_HEADER and length < 1 << 16 else b""
        if opcode != fmt.OP_HEADER or len(body) != length:
            raise NotMcapError(f"{self.path}: the MCAP header record is missing or cut off")
        try:
            cursor = fmt.Cursor(body)
            profile, library = cursor.string(), cursor.string()
        except (ValueError, UnicodeDecodeError) as error:
            raise NotMcapError(f"{self.path}: malformed MCAP header ({error})") from None
        if profile != fmt.PROFILE:
            raise NotMcapError(f"{self.path}: MCAP profile is {profile!r}, not a ROS 2 ('ros2') bag")
        return library

    def _read_summary(self) -> bool:
        """Load schemas, channels, chunk index and statistics from the summary; False if there is none."""
        if self.size < self.data_start + fmt.FOOTER_LENGTH:
            return False
        self._file.seek(self.size - fmt.FOOTER_LENGTH)
        tail = self._file.read(fmt.FOOTER_LENGTH)
        opcode, length = fmt.RECORD_HEAD.unpack_from(tail)
        if tail[-len(fmt.MAGIC):] != fmt.MAGIC or opcode != fmt.OP_FOOTER or length != 20:
            return False
        summary_start = fmt.U64.unpack_from(tail, fmt.RECORD_HEAD.size)[0]
        summary_end = self.size - fmt.FOOTER_LENGTH
        if not self.data_start <= summary_start <= summary_end:
            log.warning("%s: footer points outside the file; scanning it instead", self.path)
            return False
        self._file.seek(summary_start)
        summary = self._file.read(summary_end - summary_start)
        try:
            chunks = list(self._parse_summary(summary))
        except (ValueError, UnicodeDecodeError) as error:
            log.warning("%s: unreadable summary (%s); scanning the file instead", self.path, error)
            self._schemas.clear()
            self.channels.clear()
            self.message_counts = None
            return False
        self.chunks = sorted(chunks, key=lambda c: c.offset)
        return True

    def _parse_summary(self, summary: bytes) -> Iterator[ChunkRef]:
        cursor = fmt.Cursor(summary)
        while cursor.offset < len(summary):
            opcode = cursor.take(1)[0]
            body = fmt.Cursor(cursor.bytes64())
            if opcode == fmt.OP_SCHEMA or opcode == fmt.OP_CHANNEL:
                self._definition(opcode, body)
            elif opcode == fmt.OP_CHUNK_INDEX:
                start_ns, end_ns, offset, length = body.u64(), body.u64(), body.u64(), body.u64()
                if offset < self.data_start or offset + length > self.size:
                    raise ValueError(f"chunk index points outside the file ({offset}+{length})")
                yield ChunkRef(offset, length, start_ns, end_ns)
            elif opcode == fmt.OP_STATISTICS:
                body.take(8 + 2 + 4 + 4 + 4 + 4 + 8 + 8)
                counts = fmt.Cursor(body.bytes32())
                self.message_counts = {}
                while counts.offset < len(counts.data):
                    channel_id = counts.u16()
                    self.message_counts[channel_id] = counts.u64()

    def _scan(self) -> None:
        """Walk the top-level records of an unfinished file; stop at the first that is cut off or malformed."""
        self._file.seek(self.data_start)
        offset = self.data_start
        while offset < self.size:
            head = self._file.read(fmt.RECORD_HEAD.size)
            if len(head) < fmt.RECORD_HEAD.size:
                self.damage = f"the file ends inside a record header at byte {offset}"
                return
            opcode, length = fmt.RECORD_HEAD.unpack(head)
            end = offset + fmt.RECORD_HEAD.size + length
            if end > self.size:
                what = "chunk" if opcode == fmt.OP_CHUNK else f"record (opcode 0x{opcode:02x})"
                self.damage = f"the file ends inside a {what} at byte {offset} ({end - self.size} bytes missing)"
                return
            if opcode in (fmt.OP_SCHEMA, fmt.OP_CHANNEL):
                try:
                    self._definition(opcode, fmt.Cursor(self._file.read(length)))
                except (ValueError, UnicodeDecodeError) as error:
                    self.damage = f"malformed record at byte {offset}: {error}"
                    return
            elif opcode == fmt.OP_CHUNK:
                times = self._file.read(16)
                if len(times) < 16:
                    self.damage = f"malformed chunk at byte {offset}"
                    return
                start_ns, end_ns = fmt.U64.unpack_from(times)[0], fmt.U64.unpack_from(times, 8)[0]
                self.chunks.append(ChunkRef(offset, end - offset, start_ns, end_ns))
            elif opcode in (fmt.OP_DATA_END, fmt.OP_FOOTER):
                return  # the data section ends; a summary after it was unreadable
            elif opcode not in (fmt.OP_MESSAGE_INDEX, 0x09, 0x0A, 0x0C, 0x0D):
                # 0x09-0x0D: attachments and metadata, which a session does not use. A loose message or an
                # unknown opcode in the data section is not something our writer produces: treat as damage.
                self.damage = f"unexpected record (opcode 0x{opcode:02x}) at byte {offset}"
                return
            offset = end
            self._file.seek(offset)

    def _definition(self, opcode: int, body: fmt.Cursor) -> None:
        if opcode == fmt.OP_SCHEMA:
            schema_id = body.u16()
            self._schemas[schema_id] = body.string()
            return
        channel_id, schema_id = body.u16(), body.u16()
        topic, encoding = body.string(), body.string()
        self.channels[channel_id] = Channel(channel_id, topic, self._schemas.get(schema_id, ""), encoding)

    # --- reading ---------------------------------------------------------------------------------
    def read_chunk(self, chunk: ChunkRef) -> list[Message]:
        """The chunk's messages in file order; schemas and channels found inside it are registered."""
        return self.parse_chunk(chunk, self.load_chunk(chunk))

    def open_file(self) -> BinaryIO:
        """A second handle on the file, for a thread that loads chunks ahead of the reader."""
        return self.path.open("rb")

    def load_chunk(self, chunk: ChunkRef, file: BinaryIO | None = None) -> bytes:
        """Read, decompress and check one chunk (no shared state: safe on another thread with its own file)."""
        file = file or self._file
        file.seek(chunk.offset)
        data = file.read(chunk.length)
        where = f"chunk at byte {chunk.offset}"
        if len(data) != chunk.length:
            raise ChunkError(f"{where} is cut off")
        try:
            opcode, length = fmt.RECORD_HEAD.unpack_from(data)
            if opcode != fmt.OP_CHUNK or fmt.RECORD_HEAD.size + length != chunk.length:
                raise ChunkError(f"{where} is overwritten (no chunk record there)")
            body = fmt.Cursor(data, fmt.RECORD_HEAD.size)
            _, _, size, crc = fmt.CHUNK_HEAD.unpack(body.take(fmt.CHUNK_HEAD.size))
            compression = body.string()
            raw = fmt.decompress(body.bytes64(), compression, size)
        except ChunkError:
            raise
        except (ValueError, UnicodeDecodeError) as error:
            raise ChunkError(f"{where} is damaged: {error}") from None
        if crc and zlib.crc32(raw) != crc:
            raise ChunkError(f"{where} is damaged: its CRC does not match its contents")
        return raw

    def parse_chunk(self, chunk: ChunkRef, raw: bytes) -> list[Message]:
        try:
            return list(self._records(raw))
        except (ValueError, UnicodeDecodeError) as error:
            raise ChunkError(f"chunk at byte {chunk.offset} is damaged: {error}") from None

    def _records(self, raw: bytes) -> Iterator[Message]:
        cursor = fmt.Cursor(raw)
        while cursor.offset < len(raw):
            opcode = cursor.take(1)[0]
            body = cursor.bytes64()
            if opcode == fmt.OP_MESSAGE:
                if len(body) < fmt.MESSAGE_HEAD.size:
                    raise ValueError("message record shorter than its header")
                channel_id, _, log_time, _ = fmt.MESSAGE_HEAD.unpack_from(body)
                channel = self.channels.get(channel_id)
                if channel is None:
                    raise ValueError(f"message on undeclared channel {channel_id}")
                yield Message(channel, log_time, body[fmt.MESSAGE_HEAD.size:])
            elif opcode in (fmt.OP_SCHEMA, fmt.OP_CHANNEL):
                self._definition(opcode, fmt.Cursor(body))
