"""The simulated Create's body: differential-drive kinematics and wheel odometry errors.

The true pose follows seed 001 Eq. 1-6 from the wheel speeds. The wheel
distances the encoders report differ from the true ones by a per-wheel scale
bias and random noise, and the firmware turns them into an angle with the
nominal wheel base while the wheels really turn about a wider effective base
(tyre scrub on carpet). That last effect is what makes the seed's Create read
a turn in place 15-35 % off; the default profile reproduces it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.records import OdomDelta, Pose2D
from drivers.sim.world import World

CREATE1_WHEELBASE_M = 0.258
CREATE2_WHEELBASE_M = 0.235
ROBOT_RADIUS_M = 0.17


@dataclass(frozen=True, slots=True)
class OdometryErrorProfile:
    """How wrong the wheel encoders are. Scales multiply the true wheel travel."""

    left_scale: float = 1.01
    right_scale: float = 0.995
    # Encoder-reported turn / true turn for a spin in place: true base / nominal base.
    turn_scale: float = 1.25
    noise_per_sqrt_m: float = 0.004  # std of each wheel's distance error per sqrt(metre)

    @staticmethod
    def perfect() -> OdometryErrorProfile:
        return OdometryErrorProfile(1.0, 1.0, 1.0, 0.0)


@dataclass(frozen=True, slots=True)
class BumpState:
    left: bool = False
    right: bool = False


class SimRobotBody:
    """Mutable state of one simulated robot; owned by a single simulator thread."""

    def __init__(self, world: World, start: Pose2D, rng: np.random.Generator,
                 profile: OdometryErrorProfile | None = None,
                 wheelbase_m: float = CREATE1_WHEELBASE_M) -> None:
        self.world = world
        self.pose = start
        self.profile = profile or OdometryErrorProfile()
        self.wheelbase_m = wheelbase_m
        self.rng = rng
        self.left_speed_mps = 0.0
        self.right_speed_mps = 0.0
        self.bump = BumpState()
        # Cumulative wheel travel as the encoders see it, and as it truly was.
        self.measured_left_m = 0.0
        self.measured_right_m = 0.0
        self.true_left_m = 0.0
        self.true_right_m = 0.0
        self.time_s = 0.0

    def set_wheel_speeds(self, left_mps: float, right_mps: float) -> None:
        self.left_speed_mps = float(left_mps)
        self.right_speed_mps = float(right_mps)

    def set_twist(self, v_mps: float, omega_radps: float) -> None:
        half = 0.5 * omega_radps * self.wheelbase_m
        self.set_wheel_speeds(v_mps - half, v_mps + half)

    @property
    def cliff(self) -> bool:
        return self.world.cliff_at(self.pose.x_m, self.pose.y_m)

    def step(self, dt_s: float) -> None:
        """Advance by dt_s: move unless blocked, then update the encoder readings."""
        left = self.left_speed_mps * dt_s
        right = self.right_speed_mps * dt_s
        distance = 0.5 * (left + right)
        turn = (right - left) / self.wheelbase_m
        candidate = self.pose.compose(_arc(distance, turn))
        blocked = distance != 0.0 and self.world.collides(candidate.x_m, candidate.y_m, ROBOT_RADIUS_M)
        if blocked:
            side = self._bump_side(candidate)
            self.bump = BumpState(left=side >= 0, right=side <= 0)
            left = right = 0.0
            # Pushing against an obstacle still lets the robot turn in place.
            if abs(turn) > 0:
                half = 0.5 * turn * self.wheelbase_m
                left, right = -half, half
            candidate = self.pose.compose(_arc(0.0, (right - left) / self.wheelbase_m))
        else:
            self.bump = BumpState()
        self.pose = candidate
        self._accumulate_encoders(left, right)
        self.time_s += dt_s

    def _accumulate_encoders(self, left_m: float, right_m: float) -> None:
        p = self.profile
        self.true_left_m += left_m
        self.true_right_m += right_m
        # Spin component is exaggerated by turn_scale; translation is not.
        mean = 0.5 * (left_m + right_m)
        diff = 0.5 * (right_m - left_m) * p.turn_scale
        noise = p.noise_per_sqrt_m * math.sqrt(abs(left_m) + abs(right_m) + 1e-12)
        noisy = self.rng.normal(0.0, noise, 2) if noise > 0 else (0.0, 0.0)
        self.measured_left_m += (mean - diff) * p.left_scale + float(noisy[0])
        self.measured_right_m += (mean + diff) * p.right_scale + float(noisy[1])

    def _bump_side(self, candidate: Pose2D) -> int:
        """+1 left, -1 right, 0 both: which bumper an obstacle ahead would press."""
        c, s = math.cos(self.pose.yaw_rad), math.sin(self.pose.yaw_rad)
        probe = ROBOT_RADIUS_M * 0.7
        lx, ly = self.pose.x_m + c * 0.05 - s * probe, self.pose.y_m + s * 0.05 + c * probe
        rx, ry = self.pose.x_m + c * 0.05 + s * probe, self.pose.y_m + s * 0.05 - c * probe
        shift_x, shift_y = candidate.x_m - self.pose.x_m, candidate.y_m - self.pose.y_m
        hit_left = self.world.collides(lx + shift_x, ly + shift_y, 0.12)
        hit_right = self.world.collides(rx + shift_x, ry + shift_y, 0.12)
        if hit_left and not hit_right:
            return 1
        if hit_right and not hit_left:
            return -1
        return 0



def _arc(distance_m: float, turn_rad: float) -> Pose2D:
    return OdomDelta.from_arc(0.0, distance_m, turn_rad).as_pose()
