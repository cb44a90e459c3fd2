"""RPLIDAR A1 protocol: request and descriptor bytes, node decoding, and a parser that never trusts a bad node."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.laser import rplidar_protocol as rp


def test_request_and_descriptor_bytes() -> None:
    assert (rp.SCAN, rp.STOP, rp.RESET, rp.GET_INFO, rp.GET_HEALTH) == (
        b"\xa5\x20", b"\xa5\x25", b"\xa5\x40", b"\xa5\x50", b"\xa5\x52")
    assert bytes.fromhex("A5 5A 05 00 00 40 81") == rp.SCAN_DESCRIPTOR
    (desc,) = rp.RplidarParser().feed(bytes.fromhex("A5 5A 05 00 00 40 81"))
    assert desc == rp.Descriptor(5, rp.SEND_MULTI, rp.TYPE_SCAN)


def test_node_layout_follows_the_protocol() -> None:
    raw = rp.encode_node(True, 47, 90.5, 1234.25)
    assert raw[0] & 0b11 == 0b01 and raw[0] >> 2 == 47 and raw[1] & 1 == 1
    assert ((raw[1] >> 1) | (raw[2] << 7)) == round(90.5 * 64)
    assert (raw[3] | raw[4] << 8) == round(1234.25 * 4)
    node = rp.decode_node(raw)
    assert (node.new_scan, node.quality, node.angle_deg, node.distance_mm) == (True, 47, 90.5, 1234.25)
    assert rp.decode_node(rp.encode_node(False, 0, 359.99, 0.0)).new_scan is False


def test_info_and_health_replies() -> None:
    info = rp.DeviceInfo(0x18, (1, 29), 7, "00112233445566778899AABBCCDDEEFF")
    parser = rp.RplidarParser()
    out = parser.feed(rp.INFO_DESCRIPTOR + rp.encode_info(info) + rp.HEALTH_DESCRIPTOR
                      + rp.encode_health(rp.Health("warning", 0x102)))
    assert out[1] == info and out[3] == rp.Health("warning", 0x102)


def test_bad_check_bits_are_counted_and_skipped_and_the_stream_resyncs() -> None:
    good = [rp.encode_node(i == 0, 40, i * 10.0, 1000.0 + i) for i in range(5)]
    bad_flag = bytes([good[2][0] | 0b11]) + good[2][1:]  # S and !S both set
    bad_check = bytes([good[3][0], good[3][1] & 0xFE]) + good[3][2:]  # C = 0
    parser = rp.RplidarParser()
    out = parser.feed(rp.SCAN_DESCRIPTOR + good[0] + good[1] + bad_flag + bad_check + good[4])
    nodes = [m for m in out if isinstance(m, rp.Node)]
    assert nodes[:2] == [rp.decode_node(good[0]), rp.decode_node(good[1])]
    assert nodes[-1] == rp.decode_node(good[4])
    assert parser.bad_nodes >= 2 and all(n.checks_hold for n in nodes)


def test_the_reset_banner_is_skipped() -> None:
    parser = rp.RplidarParser()
    out = parser.feed(b"RP LIDAR System.\r\nFirmware Ver 1.29\r\n" + rp.HEALTH_DESCRIPTOR + b"\x00\x00\x00")
    assert out[-1] == rp.Health("good", 0)


def test_bad_descriptor_values_are_refused() -> None:
    with pytest.raises(ValueError):
        rp.descriptor(1 << 30, 0, 0)


def splits(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts})
    edges = [0, *points, len(data)]
    return [data[a:b] for a, b in zip(edges, edges[1:], strict=False)]


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=800), st.lists(st.integers(0, 10_000), max_size=12), st.booleans())
def test_random_bytes_never_raise_and_never_yield_a_node_failing_its_checks(data: bytes, cuts: list[int],
                                                                             streaming: bool) -> None:
    parser = rp.RplidarParser()
    prefix = rp.SCAN_DESCRIPTOR if streaming else b""
    for chunk in splits(prefix + data, cuts):
        for message in parser.feed(chunk):
            if isinstance(message, rp.Node):
                assert message.checks_hold


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 359.9), st.floats(0, 16000), st.integers(0, 3)), min_size=1, max_size=60),
       st.lists(st.integers(0, 10_000), max_size=12))
def test_valid_nodes_in_any_split_come_through_in_order(nodes: list[tuple[float, float, int]],
                                                        cuts: list[int]) -> None:
    raw = [rp.encode_node(i % 17 == 0, q * 15, a, d) for i, (a, d, q) in enumerate(nodes)]
    parser = rp.RplidarParser()
    got = [m for chunk in splits(rp.SCAN_DESCRIPTOR + b"".join(raw), cuts) for m in parser.feed(chunk)]
    assert got[0] == rp.Descriptor(5, rp.SEND_MULTI, rp.TYPE_SCAN)
    assert got[1:] == [rp.decode_node(r) for r in raw]
    assert parser.bad_nodes == 0
