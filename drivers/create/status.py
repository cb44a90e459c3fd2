"""Immutable status and event records the driver hands to other threads."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

from drivers.create.codec import OIMode


class LinkState(Enum):
    CLOSED = "closed"
    CONNECTING = "connecting"
    CONNECTED = "connected"
    RECONNECTING = "reconnecting"


@dataclass(frozen=True, slots=True)
class Hazards:
    """Bumpers, wheel drops and cliff sensors from one sensor frame."""

    bump_left: bool = False
    bump_right: bool = False
    wheel_drop_left: bool = False
    wheel_drop_right: bool = False
    caster_drop: bool = False  # Create 1 only
    cliff_left: bool = False
    cliff_front_left: bool = False
    cliff_front_right: bool = False
    cliff_right: bool = False

    @property
    def bump(self) -> bool:
        return self.bump_left or self.bump_right

    @property
    def wheel_drop(self) -> bool:
        return self.wheel_drop_left or self.wheel_drop_right or self.caster_drop

    @property
    def cliff(self) -> bool:
        return self.cliff_left or self.cliff_front_left or self.cliff_front_right or self.cliff_right

    @property
    def any(self) -> bool:
        return self.bump or self.wheel_drop or self.cliff

    @staticmethod
    def from_packets(values: Mapping[int, int]) -> Hazards:
        bits = values.get(7, 0)
        return Hazards(
            bump_left=bool(bits & 0x02), bump_right=bool(bits & 0x01),
            wheel_drop_left=bool(bits & 0x08), wheel_drop_right=bool(bits & 0x04),
            caster_drop=bool(bits & 0x10),
            cliff_left=bool(values.get(9, 0)), cliff_front_left=bool(values.get(10, 0)),
            cliff_front_right=bool(values.get(11, 0)), cliff_right=bool(values.get(12, 0)),
        )

    def describe(self) -> str:
        parts = [name for name, on in (("bump", self.bump), ("cliff", self.cliff),
                                       ("wheel drop", self.wheel_drop)) if on]
        return ", ".join(parts) or "none"


@dataclass(frozen=True, slots=True)
class Battery:
    voltage_mv: int = 0
    current_ma: int = 0
    charge_mah: int = 0
    capacity_mah: int = 0
    charging_state: int = 0

    @property
    def fraction(self) -> float | None:
        return self.charge_mah / self.capacity_mah if self.capacity_mah > 0 else None


@dataclass(frozen=True, slots=True)
class RobotStatus:
    link: LinkState
    model: str
    hazards: Hazards
    battery: Battery
    oi_mode: OIMode | None
    frames_received: int
    corrupt_frames: int
    safety_override: bool
    last_error: str | None
    stamp_s: float


@dataclass(frozen=True, slots=True)
class RobotEvent:
    """Something an operator should hear about: kind is one of the EVENT_* names."""

    kind: str
    message: str
    status: RobotStatus


EVENT_CONNECTED = "connected"
EVENT_LINK_LOST = "link_lost"
EVENT_SAFETY_STOP = "safety_stop"
EVENT_DEAD_MAN_STOP = "dead_man_stop"
EVENT_MODE_CHANGED = "mode_changed"
EVENT_BLOCKED = "blocked"
