"""SCIP 2.0 codec and parser: the manual's examples byte for byte, and a parser that garbage cannot fool."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.laser import scip


def test_the_manuals_encoding_examples() -> None:
    assert scip.decode(b"CB") == 1234
    assert scip.decode(b"1Dh") == 5432
    assert scip.encode(1234, 2) == b"CB"
    assert scip.encode(5432, 3) == b"1Dh"
    np.testing.assert_array_equal(scip.decode_array(b"1Dh1Dh", 3), [5432, 5432])
    with pytest.raises(ValueError):
        scip.encode(1 << 12, 2)


def test_line_checksum_is_the_low_six_bits_of_the_sum_plus_0x30() -> None:
    # hardware.md: (sum of line bytes & 0x3F) + 0x30. Status "00" -> "00P", scan status "99" -> "99b".
    assert bytes([scip.checksum(b"00")]) == b"P"
    assert scip.status_line("00") == b"00P\n"
    assert scip.status_line("99") == b"99b\n"
    line = b"0B4<?:k"
    assert scip.checksum(line) == (sum(line) & 0x3F) + 0x30
    # PP's DMIN line: the sum covers the bytes before ';' (the manual's "DMIN:20;4").
    assert scip.info_line("DMIN", "20") == b"DMIN:20;4\n"


def test_md_command_bytes() -> None:
    assert scip.md_command(44, 725) == b"MD0044072501000\n"
    assert scip.md_command(0, 768, cluster=2, interval=1, scans=5, three_char=False) == b"MS0000076802105\n"
    with pytest.raises(ValueError):
        scip.md_command(725, 44)


def scan_block(values: list[int], stamp_ms: int, start: int = 0, cluster: int = 1, three: bool = True) -> bytes:
    chars = 3 if three else 2
    end = start + cluster * len(values) - 1
    echo = f"{'MD' if three else 'MS'}{start:04d}{end:04d}{cluster:02d}000".encode()
    payload = b"".join(scip.encode(v, chars) for v in values)
    stamp = scip.with_checksum(scip.encode(stamp_ms, 4)) + b"\n"
    return echo + b"\n" + scip.status_line("99") + stamp + scip.encode_data_lines(payload) + b"\n"


def test_a_scan_reply_straddling_data_lines_decodes() -> None:
    values = list(range(20, 20 + 100))  # 300 characters: a value straddles every 64-character line
    block = scan_block(values, 123456)
    (reply,) = scip.ScipParser().feed(block)
    assert isinstance(reply, scip.ScanReply)
    assert (reply.start_step, reply.end_step, reply.cluster, reply.timestamp_ms) == (0, 99, 1, 123456)
    np.testing.assert_array_equal(reply.values, values)
    assert not reply.values.flags.writeable


def test_info_replies_and_acks() -> None:
    vv = (b"VV\n" + scip.status_line("00") + scip.info_line("VEND", "Hokuyo")
          + scip.info_line("PROT", "SCIP 2.0") + b"\n")
    ack = b"MD0044072501000\n00P\n\n"
    parser = scip.ScipParser()
    vv_reply, md_ack = parser.feed(vv + ack)
    assert isinstance(vv_reply, scip.Reply) and vv_reply.as_dict() == {"VEND": "Hokuyo", "PROT": "SCIP 2.0"}
    assert isinstance(md_ack, scip.Reply) and (md_ack.echo, md_ack.status) == (b"MD0044072501000", "00")


def test_a_bad_checksum_drops_the_whole_scan_and_is_counted() -> None:
    good = scan_block([1000, 2000, 3000], 5)
    bad = bytearray(good)
    bad[bad.index(b"99b\n") + 5] ^= 0x01  # one timestamp character
    parser = scip.ScipParser()
    out = parser.feed(b"noise" + bytes(bad) + good)
    assert len(out) == 1 and out[0].timestamp_ms == 5  # type: ignore[union-attr]
    assert parser.corrupt_replies == 1


def test_garbage_glued_before_the_echo_is_skipped() -> None:
    (reply,) = scip.ScipParser().feed(b"\x00\xffjunk" + scan_block([42], 9))
    assert isinstance(reply, scip.ScanReply) and reply.values.tolist() == [42]


def test_timestamp_unwraps_across_the_24_bit_wrap() -> None:
    clock = scip.TimestampUnwrapper()
    raw = [(1 << 24) - 200, (1 << 24) - 100, 0, 100, 100]
    assert [clock.unwrap(r) for r in raw] == [(1 << 24) - 200, (1 << 24) - 100, 1 << 24, (1 << 24) + 100,
                                              (1 << 24) + 100]


def splits(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts})
    edges = [0, *points, len(data)]
    return [data[a:b] for a, b in zip(edges, edges[1:], strict=False)]


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=600), st.lists(st.integers(0, 10_000), max_size=12))
def test_random_bytes_in_random_splits_never_raise(data: bytes, cuts: list[int]) -> None:
    parser = scip.ScipParser()
    for chunk in splits(data, cuts):
        for message in parser.feed(chunk):
            assert isinstance(message, scip.Reply | scip.ScanReply)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.lists(st.integers(0, 4095), min_size=1, max_size=40), st.integers(0, (1 << 24) - 1),
                          st.booleans(), st.integers(0, 10_000), st.integers(1, 63)), min_size=1, max_size=6),
       st.lists(st.integers(0, 100_000), max_size=20), st.binary(max_size=40))
def test_no_corrupted_scan_is_ever_yielded(frames: list[tuple[list[int], int, bool, int, int]], cuts: list[int],
                                          noise: bytes) -> None:
    stream = bytearray(noise)
    intact = []
    recoverable = 0  # intact frames not right after a corrupt one (a corrupt terminator merges the next in)
    previous_corrupt = False
    for values, stamp, corrupt, where, flip in frames:
        recoverable += 0 if corrupt or previous_corrupt else 1
        previous_corrupt = corrupt
        block = bytearray(scan_block(values, stamp))
        if corrupt:
            # One byte after the echo (which has no checksum; UrgLaser checks it against its request),
            # flipped in its low 6 bits: the line's sum mod 64 always changes.
            echo_end = block.index(b"\n") + 1
            block[echo_end + where % (len(block) - echo_end)] ^= flip
        else:
            intact.append((stamp, values))
        stream += block
    parser = scip.ScipParser()
    got = [m for chunk in splits(bytes(stream), cuts) for m in parser.feed(chunk)]
    for message in got:
        assert isinstance(message, scip.ScanReply)
        assert (message.timestamp_ms, message.values.tolist()) in intact
    # Every recoverable frame comes through, except that the noise may swallow the first.
    assert len(got) >= recoverable - 1
