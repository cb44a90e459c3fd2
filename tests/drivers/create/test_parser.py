"""Stream parser: resync after garbage, ASCII and split input; property tests with hypothesis."""

from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.create import codec
from drivers.create.parser import StreamParser

LAYOUT = (7, 43, 44, 35, 25, 22)
ASCII_LINES = [b"battery-current-zero 258\r\n", b"bl-start\r\nSTR730\r\n", b"2015-08-11-1648-L   \r\n"]


def frame(left: int, right: int, mode: int = 2) -> bytes:
    return codec.encode_stream_frame(LAYOUT, {7: 0, 43: left, 44: right, 35: mode, 25: 2000, 22: 15000})


def test_split_byte_by_byte_gives_the_same_frames() -> None:
    data = frame(1, 2) + frame(3, 4)
    parser = StreamParser([LAYOUT])
    got = [f for b in data for f in parser.feed(bytes([b]))]
    assert [(f.values[43], f.values[44]) for f in got] == [(1, 2), (3, 4)]


def test_ascii_between_frames_is_skipped_without_counting_corruption() -> None:
    parser = StreamParser([LAYOUT])
    got = parser.feed(frame(1, 1) + ASCII_LINES[0] + frame(2, 2) + ASCII_LINES[1])
    assert [f.values[43] for f in got] == [1, 2]
    assert parser.corrupt_frames == 0
    assert parser.skipped_bytes == len(ASCII_LINES[0]) + len(ASCII_LINES[1])


def test_corrupt_frame_is_counted_and_the_next_one_recovered() -> None:
    bad = bytearray(frame(5, 5))
    bad[5] ^= 0x40
    parser = StreamParser([LAYOUT])
    got = parser.feed(bytes(bad) + frame(6, 6))
    assert [f.values[43] for f in got] == [6]
    assert parser.corrupt_frames == 1


def test_truncated_frame_followed_by_a_good_one() -> None:
    parser = StreamParser([LAYOUT])
    got = parser.feed(frame(7, 7)[:9] + frame(8, 8))
    assert [f.values[43] for f in got] == [8]


def test_a_header_byte_just_before_a_frame_does_not_hide_it() -> None:
    parser = StreamParser([LAYOUT])
    got = parser.feed(bytes([19, 16]) + frame(9, 9))
    assert [f.values[43] for f in got] == [9]


def test_generic_mode_decodes_groups() -> None:
    data = codec.encode_stream_frame([2, 35], {17: 1, 18: 2, 19: -5, 20: 7, 35: 3})
    got = StreamParser().feed(data)
    assert got[0].packet_ids == (2, 35)
    assert dict(got[0].values) == {17: 1, 18: 2, 19: -5, 20: 7, 35: 3}


def checksum_ok(raw: bytes) -> bool:
    return raw[0] == 19 and raw[1] == len(raw) - 3 and sum(raw) & 0xFF == 0


segment = st.one_of(
    st.tuples(st.just("frame"), st.integers(0, 65535), st.integers(0, 65535)),
    st.tuples(st.just("garbage"), st.binary(min_size=1, max_size=40)),
    st.tuples(st.just("ascii"), st.sampled_from(ASCII_LINES)),
)


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.lists(segment, max_size=25), st.lists(st.integers(0, 2000), max_size=12))
def test_property_recovers_every_good_frame(segments: list[tuple], cuts: list[int]) -> None:
    data = b""
    expected = []
    for seg in segments:
        if seg[0] == "frame":
            data += frame(seg[1], seg[2])
            expected.append((seg[1], seg[2]))
        else:
            data += seg[1]
    # Garbage at the very end may leave a started frame waiting; the good frames are all before it.
    parser = StreamParser([LAYOUT])
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    got = []
    for a, b in zip(points, points[1:], strict=False):
        got.extend(parser.feed(data[a:b]))
    assert all(checksum_ok(f.raw) for f in got)
    assert [(f.values[43], f.values[44]) for f in got] == expected


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.binary(max_size=600), st.integers(1, 64))
def test_property_random_bytes_never_raise_or_yield_bad_checksums(data: bytes, chunk: int) -> None:
    for parser in (StreamParser(), StreamParser([LAYOUT]), StreamParser(header_in_checksum=False)):
        for i in range(0, len(data), chunk):
            for f in parser.feed(data[i:i + chunk]):
                bias = 0 if parser.header_in_checksum else 19
                assert f.raw[0] == 19 and (sum(f.raw) - bias) & 0xFF == 0
        assert parser.skipped_bytes <= len(data)
