"""The Open Interface sensor packet table: sizes, signedness and groups.

One table serves both models: the original Create knows packets 0-42 and the
Create 2 (Roomba 600 OI) adds 43-58 and groups 100-107. Sizes are checked
against both specs; see ../shared/reference/hardware.md.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class PacketSpec:
    packet_id: int
    size: int
    signed: bool
    name: str


def _p(packet_id: int, size: int, signed: bool, name: str) -> tuple[int, PacketSpec]:
    return packet_id, PacketSpec(packet_id, size, signed, name)


SINGLE_PACKETS: dict[int, PacketSpec] = dict([
    _p(7, 1, False, "bumps_wheel_drops"),
    _p(8, 1, False, "wall"),
    _p(9, 1, False, "cliff_left"),
    _p(10, 1, False, "cliff_front_left"),
    _p(11, 1, False, "cliff_front_right"),
    _p(12, 1, False, "cliff_right"),
    _p(13, 1, False, "virtual_wall"),
    _p(14, 1, False, "overcurrents"),
    _p(15, 1, False, "dirt_detect"),
    _p(16, 1, False, "unused_16"),
    _p(17, 1, False, "ir_opcode"),
    _p(18, 1, False, "buttons"),
    _p(19, 2, True, "distance_mm"),
    _p(20, 2, True, "angle_deg"),
    _p(21, 1, False, "charging_state"),
    _p(22, 2, False, "voltage_mv"),
    _p(23, 2, True, "current_ma"),
    _p(24, 1, True, "temperature_c"),
    _p(25, 2, False, "battery_charge_mah"),
    _p(26, 2, False, "battery_capacity_mah"),
    _p(27, 2, False, "wall_signal"),
    _p(28, 2, False, "cliff_left_signal"),
    _p(29, 2, False, "cliff_front_left_signal"),
    _p(30, 2, False, "cliff_front_right_signal"),
    _p(31, 2, False, "cliff_right_signal"),
    _p(32, 1, False, "user_digital_inputs"),   # Create 2: unused byte
    _p(33, 2, False, "user_analog_input"),     # Create 2: unused two bytes
    _p(34, 1, False, "charging_sources"),
    _p(35, 1, False, "oi_mode"),
    _p(36, 1, False, "song_number"),
    _p(37, 1, False, "song_playing"),
    _p(38, 1, False, "stream_packet_count"),
    _p(39, 2, True, "requested_velocity_mm_s"),
    _p(40, 2, True, "requested_radius_mm"),
    _p(41, 2, True, "requested_right_velocity_mm_s"),
    _p(42, 2, True, "requested_left_velocity_mm_s"),
    # Create 2 only from here. Encoder counts roll over at 65536: decode unsigned
    # and let odometry.encoder_step() take the wrapped difference.
    _p(43, 2, False, "left_encoder_counts"),
    _p(44, 2, False, "right_encoder_counts"),
    _p(45, 1, False, "light_bumper"),
    _p(46, 2, False, "light_bump_left_signal"),
    _p(47, 2, False, "light_bump_front_left_signal"),
    _p(48, 2, False, "light_bump_center_left_signal"),
    _p(49, 2, False, "light_bump_center_right_signal"),
    _p(50, 2, False, "light_bump_front_right_signal"),
    _p(51, 2, False, "light_bump_right_signal"),
    _p(52, 1, False, "ir_opcode_left"),
    _p(53, 1, False, "ir_opcode_right"),
    _p(54, 2, True, "left_motor_current_ma"),
    _p(55, 2, True, "right_motor_current_ma"),
    _p(56, 2, True, "main_brush_current_ma"),
    _p(57, 2, True, "side_brush_current_ma"),
    _p(58, 1, False, "stasis"),
])

GROUPS: dict[int, tuple[int, ...]] = {
    0: tuple(range(7, 27)),
    1: tuple(range(7, 17)),
    2: tuple(range(17, 21)),
    3: tuple(range(21, 27)),
    4: tuple(range(27, 35)),
    5: tuple(range(35, 43)),
    6: tuple(range(7, 43)),
    100: tuple(range(7, 59)),
    101: tuple(range(43, 59)),
    106: tuple(range(46, 52)),
    107: tuple(range(54, 59)),
}

CREATE1_MAX_PACKET_ID = 42
CREATE2_MAX_PACKET_ID = 58


def members(packet_id: int) -> tuple[int, ...]:
    """The single packets a packet id stands for (itself, or a group's members)."""
    if packet_id in SINGLE_PACKETS:
        return (packet_id,)
    if packet_id in GROUPS:
        return GROUPS[packet_id]
    raise ValueError(f"unknown sensor packet id {packet_id}")


def packet_size(packet_id: int) -> int:
    """Data bytes of a single packet or a group."""
    return sum(SINGLE_PACKETS[m].size for m in members(packet_id))


def is_known(packet_id: int) -> bool:
    return packet_id in SINGLE_PACKETS or packet_id in GROUPS


def supported_by(packet_id: int, max_packet_id: int) -> bool:
    """Whether a model whose highest single packet is max_packet_id knows this id."""
    return is_known(packet_id) and all(m <= max_packet_id for m in members(packet_id))
