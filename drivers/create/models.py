"""What differs between the original Create and the Create 2, in one record each."""

from __future__ import annotations

from dataclasses import dataclass

from drivers.create.packets import CREATE1_MAX_PACKET_ID, CREATE2_MAX_PACKET_ID

STREAM_PERIOD_S = 0.015  # the OI updates sensors and sends a stream frame every 15 ms

# Safety and status packets streamed on both models: bumps and wheel drops, the
# four cliffs, charging state, voltage, current, charge, capacity, OI mode.
STATUS_PACKETS = (7, 9, 10, 11, 12, 21, 22, 23, 25, 26, 35)


@dataclass(frozen=True, slots=True)
class RobotModel:
    name: str
    baud: int
    wheelbase_m: float
    max_packet_id: int
    # "encoders": 43/44 every frame; "distance_angle": 19/20, read sparingly
    # because the Create 1 drops the sub-degree remainder of every angle read.
    odometry: str
    stream_packets: tuple[int, ...]
    odometry_packets: tuple[int, ...]
    has_stop_opcode: bool

    @property
    def stream_with_odometry(self) -> tuple[int, ...]:
        return self.stream_packets + self.odometry_packets


CREATE1 = RobotModel("create1", 57600, 0.258, CREATE1_MAX_PACKET_ID, "distance_angle",
                     STATUS_PACKETS, (19, 20), has_stop_opcode=False)
CREATE2 = RobotModel("create2", 115200, 0.235, CREATE2_MAX_PACKET_ID, "encoders",
                     STATUS_PACKETS + (43, 44), (), has_stop_opcode=True)
MODELS = {m.name: m for m in (CREATE1, CREATE2)}


def robot_model(name: str) -> RobotModel:
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown robot model {name!r} (known: {', '.join(MODELS)})") from None
