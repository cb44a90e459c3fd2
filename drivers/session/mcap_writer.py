"""A small chunked MCAP writer that leaves a readable file at every chunk boundary.

Why not rosbags' own writer: it writes a bag *folder* (metadata.yaml beside
the .mcap) and keeps chunks in Python buffers until close. A session is one
file, and a SIGKILL must lose at most the chunk being filled, so every closed
chunk is written and flushed at once, followed by its message indexes; the
summary and footer that make the file indexed come only at `finish()`.
Readers of an unfinished file (ours, `mcap recover`) scan it from the front.
"""

from __future__ import annotations

import os
from collections import defaultdict
from dataclasses import dataclass, field
from typing import BinaryIO

from drivers.session import mcap_format as fmt


@dataclass
class _OpenChunk:
    records: bytearray = field(default_factory=bytearray)
    start_ns: int = 2**64 - 1
    end_ns: int = 0
    index: dict[int, list[tuple[int, int]]] = field(default_factory=lambda: defaultdict(list))

    def __len__(self) -> int:
        return len(self.records)


@dataclass(frozen=True, slots=True)
class _ChunkIndex:
    start_ns: int
    end_ns: int
    offset: int
    length: int
    message_index_offsets: tuple[tuple[int, int], ...]
    message_index_length: int
    compressed_size: int
    uncompressed_size: int

    def body(self, compression: str) -> bytes:
        offsets = b"".join(fmt.U16.pack(cid) + fmt.U64.pack(off) for cid, off in self.message_index_offsets)
        return (fmt.U64.pack(self.start_ns) + fmt.U64.pack(self.end_ns) + fmt.U64.pack(self.offset)
                + fmt.U64.pack(self.length) + fmt.prefixed(offsets) + fmt.U64.pack(self.message_index_length)
                + fmt.string(compression) + fmt.U64.pack(self.compressed_size) + fmt.U64.pack(self.uncompressed_size))


class McapWriter:
    """Writes schemas, channels and messages; the caller decides when a chunk is closed."""

    def __init__(self, stream: BinaryIO, *, library: str, compression_level: int = 3) -> None:
        self._out = stream
        self._level = compression_level
        self._compression = "zstd"
        self._offset = 0
        self._chunk = _OpenChunk()
        self._chunks: list[_ChunkIndex] = []
        self._schemas: dict[int, bytes] = {}
        self._channels: dict[int, bytes] = {}
        self._counts: dict[int, int] = {}
        self._sequence: dict[int, int] = defaultdict(int)
        self._start_ns = 2**64 - 1
        self._end_ns = 0
        self._finished = False
        self._write(fmt.MAGIC + fmt.record(fmt.OP_HEADER, fmt.string(fmt.PROFILE) + fmt.string(library)))

    @property
    def bytes_written(self) -> int:
        return self._offset

    @property
    def pending_bytes(self) -> int:
        """Uncompressed bytes in the chunk being filled (lost if the process dies now)."""
        return len(self._chunk)

    def add_schema(self, name: str, definition: str, *, in_chunk: bool = False) -> int:
        schema_id = len(self._schemas) + 1
        body = fmt.U16.pack(schema_id) + fmt.string(name) + fmt.string(fmt.SCHEMA_ENCODING) + fmt.string(definition)
        self._schemas[schema_id] = body
        self._put(fmt.record(fmt.OP_SCHEMA, body), in_chunk)
        return schema_id

    def add_channel(self, topic: str, schema_id: int, *, in_chunk: bool = False) -> int:
        """A channel; `in_chunk` puts its record in the open chunk (declared lazily, lost with it)."""
        channel_id = len(self._channels) + 1
        body = (fmt.U16.pack(channel_id) + fmt.U16.pack(schema_id) + fmt.string(topic)
                + fmt.string(fmt.MESSAGE_ENCODING) + fmt.string_map({}))
        self._channels[channel_id] = body
        self._counts[channel_id] = 0
        self._put(fmt.record(fmt.OP_CHANNEL, body), in_chunk)
        return channel_id

    def flush(self) -> None:
        """Push what is written to the OS, so another process (or a later reader after a kill) sees it."""
        self._out.flush()

    def write_message(self, channel_id: int, log_time_ns: int, data: bytes | memoryview) -> None:
        chunk = self._chunk
        sequence = self._sequence[channel_id]
        self._sequence[channel_id] = (sequence + 1) & 0xFFFFFFFF
        chunk.index[channel_id].append((log_time_ns, len(chunk.records)))
        head = fmt.MESSAGE_HEAD.pack(channel_id, sequence, log_time_ns, log_time_ns)
        chunk.records += fmt.RECORD_HEAD.pack(fmt.OP_MESSAGE, len(head) + len(data))
        chunk.records += head
        chunk.records += data
        chunk.start_ns = min(chunk.start_ns, log_time_ns)
        chunk.end_ns = max(chunk.end_ns, log_time_ns)
        self._counts[channel_id] += 1
        self._start_ns = min(self._start_ns, log_time_ns)
        self._end_ns = max(self._end_ns, log_time_ns)

    def close_chunk(self) -> None:
        """Compress and write the open chunk and its message indexes, then flush; a no-op when empty."""
        chunk = self._chunk
        if not chunk.records:
            return
        self._chunk = _OpenChunk()
        raw = bytes(chunk.records)
        compressed = fmt.compress(raw, self._level)
        start_ns = chunk.start_ns if chunk.index else 0
        end_ns = chunk.end_ns if chunk.index else 0
        # CRC 0 ("not computed", as the MCAP spec allows): the zstd frame carries its own checksum.
        body = (fmt.CHUNK_HEAD.pack(start_ns, end_ns, len(raw), 0)
                + fmt.string(self._compression) + fmt.U64.pack(len(compressed)))
        chunk_offset = self._offset
        self._write(fmt.RECORD_HEAD.pack(fmt.OP_CHUNK, len(body) + len(compressed)) + body)
        self._write(compressed)
        chunk_length = self._offset - chunk_offset
        offsets = []
        index_start = self._offset
        for channel_id, entries in sorted(chunk.index.items()):
            offsets.append((channel_id, self._offset))
            pairs = b"".join(fmt.U64.pack(t) + fmt.U64.pack(o) for t, o in sorted(entries))
            self._write(fmt.record(fmt.OP_MESSAGE_INDEX, fmt.U16.pack(channel_id) + fmt.prefixed(pairs)))
        self._chunks.append(_ChunkIndex(start_ns, end_ns, chunk_offset, chunk_length, tuple(offsets),
                                        self._offset - index_start, len(compressed), len(raw)))
        self.flush()

    def finish(self, *, sync: bool = True) -> None:
        """Close the last chunk and write the summary and footer that make the file indexed."""
        if self._finished:
            return
        self.close_chunk()
        self._write(fmt.record(fmt.OP_DATA_END, fmt.U32.pack(0)))
        summary_start = self._offset
        groups: list[tuple[int, int, int]] = []
        for opcode, bodies in ((fmt.OP_SCHEMA, self._schemas.values()), (fmt.OP_CHANNEL, self._channels.values()),
                               (fmt.OP_CHUNK_INDEX, [c.body(self._compression) for c in self._chunks])):
            group_start = self._offset
            for body in bodies:
                self._write(fmt.record(opcode, body))
            if self._offset > group_start:
                groups.append((opcode, group_start, self._offset - group_start))
        stats_start = self._offset
        counts = b"".join(fmt.U16.pack(cid) + fmt.U64.pack(n) for cid, n in sorted(self._counts.items()))
        messages = sum(self._counts.values())
        stats = (fmt.U64.pack(messages) + fmt.U16.pack(len(self._schemas)) + fmt.U32.pack(len(self._channels))
                 + fmt.U32.pack(0) + fmt.U32.pack(0) + fmt.U32.pack(len(self._chunks))
                 + fmt.U64.pack(self._start_ns if messages else 0) + fmt.U64.pack(self._end_ns)
                 + fmt.prefixed(counts))
        self._write(fmt.record(fmt.OP_STATISTICS, stats))
        groups.append((fmt.OP_STATISTICS, stats_start, self._offset - stats_start))
        offsets_start = self._offset
        for opcode, start, length in groups:
            self._write(fmt.record(fmt.OP_SUMMARY_OFFSET, bytes([opcode]) + fmt.U64.pack(start) + fmt.U64.pack(length)))
        footer = fmt.U64.pack(summary_start) + fmt.U64.pack(offsets_start) + fmt.U32.pack(0)
        self._write(fmt.record(fmt.OP_FOOTER, footer) + fmt.MAGIC)
        self.flush()
        if sync:
            os.fsync(self._out.fileno())
        self._finished = True

    def _put(self, data: bytes, in_chunk: bool) -> None:
        if in_chunk:
            self._chunk.records += data
        else:
            self.close_chunk()  # keep file order: this record must follow what was written before it
            self._write(data)

    def _write(self, data: bytes | memoryview) -> None:
        self._out.write(data)
        self._offset += len(data)
