"""Byte-exact checks of the OI codec against the spec's own examples."""

import pytest

from drivers.create import codec
from drivers.create.packets import GROUPS, SINGLE_PACKETS, packet_size
from drivers.create.parser import StreamParser


def test_drive_spec_example_reverse_200_radius_500() -> None:
    assert list(codec.drive(-200, 500)) == [137, 255, 56, 1, 244]


@pytest.mark.parametrize(("radius", "expected"), [
    (codec.RADIUS_STRAIGHT, [137, 0, 100, 128, 0]),
    (codec.RADIUS_STRAIGHT_ALT, [137, 0, 100, 127, 255]),
    (codec.RADIUS_SPIN_CW, [137, 0, 100, 255, 255]),
    (codec.RADIUS_SPIN_CCW, [137, 0, 100, 0, 1]),
])
def test_drive_special_radii(radius: int, expected: list[int]) -> None:
    assert list(codec.drive(100, radius)) == expected


def test_drive_direct_sends_right_wheel_first() -> None:
    assert list(codec.drive_direct(left_mm_s=-100, right_mm_s=200)) == [145, 0, 200, 255, 156]


@pytest.mark.parametrize("bad", [lambda: codec.drive(501, 0), lambda: codec.drive(0, 2001),
                                 lambda: codec.drive_direct(left_mm_s=-501, right_mm_s=0),
                                 lambda: codec.sensors(99), lambda: codec.leds(256, 0, 0),
                                 lambda: codec.baud(9600)])
def test_out_of_range_commands_are_value_errors(bad: object) -> None:
    with pytest.raises(ValueError):
        bad()  # type: ignore[operator]


def test_simple_opcodes() -> None:
    assert [codec.start(), codec.safe(), codec.full(), codec.stop(), codec.reset()] == [
        b"\x80", b"\x83", b"\x84", b"\xad", b"\x07"]
    assert list(codec.baud(115200)) == [129, 11]
    assert list(codec.baud(57600)) == [129, 10]


def test_sensor_requests_and_stream_control() -> None:
    assert list(codec.sensors(7)) == [142, 7]
    assert list(codec.query_list([7, 43, 44])) == [149, 3, 7, 43, 44]
    assert list(codec.stream([29, 13])) == [148, 2, 29, 13]  # the spec's stream example request
    assert list(codec.pause_resume_stream(False)) == [150, 0]
    assert list(codec.pause_resume_stream(True)) == [150, 1]
    assert list(codec.leds(0x0A, 128, 255)) == [139, 10, 128, 255]


def test_group_sizes_match_the_spec() -> None:
    assert {g: packet_size(g) for g in (0, 1, 2, 3, 4, 5, 6, 100, 101)} == {
        0: 26, 1: 10, 2: 6, 3: 10, 4: 14, 5: 12, 6: 52, 100: 80, 101: 28}
    assert set(GROUPS[6]) == {p for p in SINGLE_PACKETS if p <= 42}


@pytest.mark.parametrize(("packet_id", "data", "value"), [
    (19, b"\xff\x38", -200),       # distance, signed
    (20, b"\x00\x5a", 90),         # angle, signed
    (22, b"\xff\xff", 65535),      # voltage, unsigned
    (23, b"\xfe\x0c", -500),       # current, signed
    (24, b"\xff", -1),             # temperature, signed byte
    (43, b"\xff\xfe", 65534),      # encoder counts, unsigned (wrap handled in odometry)
    (35, b"\x02", 2),
])
def test_decode_value_size_and_signedness(packet_id: int, data: bytes, value: int) -> None:
    assert codec.decode_value(packet_id, data) == value
    assert codec.encode_value(packet_id, value) == data


def test_decode_value_rejects_wrong_size() -> None:
    with pytest.raises(ValueError, match="needs 2 bytes"):
        codec.decode_value(19, b"\x01")


def test_decode_group_reply() -> None:
    # Group 2: IR opcode, buttons, distance -200 mm, angle 15 deg.
    reply = bytes([255, 0, 255, 56, 0, 15])
    assert codec.decode_packets([2], reply) == {17: 255, 18: 0, 19: -200, 20: 15}


def test_create2_stream_example_checksum_includes_header() -> None:
    frame = bytes([19, 5, 29, 2, 25, 13, 0, 163])
    assert codec.encode_stream_frame([29, 13], {29: 0x0219, 13: 0}) == frame
    frames = StreamParser().feed(frame)
    assert [dict(f.values) for f in frames] == [{29: 537, 13: 0}]


def test_create1_spec_example_leaves_the_header_out() -> None:
    frame = bytes([19, 5, 29, 2, 25, 13, 0, 182])
    assert codec.encode_stream_frame([29, 13], {29: 0x0219, 13: 0}, header_in_checksum=False) == frame
    assert [dict(f.values) for f in StreamParser(header_in_checksum=False).feed(frame)] == [{29: 537, 13: 0}]
    strict = StreamParser()
    assert strict.feed(frame) == []
    assert strict.corrupt_frames == 1


def test_wheel_speeds_saturate_keeping_curvature() -> None:
    left, right = codec.wheel_speeds_mm_s(0.5, 2.0, 0.235)
    assert max(abs(left), abs(right)) == 500
    assert right / left == pytest.approx((0.5 + 0.235) / (0.5 - 0.235), rel=1e-2)
    assert codec.wheel_speeds_mm_s(0.2, 0.0, 0.235) == (200, 200)
    with pytest.raises(ValueError):
        codec.wheel_speeds_mm_s(float("nan"), 0.0, 0.235)
