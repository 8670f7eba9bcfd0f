"""The robot's joints in one table: names, servo IDs and buses, directions, offsets, limits.

Everything that must agree about a joint is defined here once: the MJCF generator takes the
names, axes and ranges; the servo emulator takes the ID, bus and servo model; the conversion
between the servo's position units (1024 steps over 300 degrees, 512 = centre) and the joint
angle uses the direction and offset. The firmware's own joint model (IDs, directions, offsets)
is a parameter table on the C side and is expected to match this one, as a real robot's
configuration matches its wiring. The 21st degree of freedom is a **waist yaw** joint between
pelvis and torso: it turns the upper body without moving the centre of mass sideways, so it
cannot spoil balance, and it serves looking and kicking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

#: One position unit of an RX-28/RX-64: 300 degrees over 1024 steps (about 0.29 degrees).
UNIT_RAD = math.radians(300.0) / 1024.0
CENTRE_UNITS = 512
MAX_UNITS = 1023

ServoModel = Literal["RX-28", "RX-64"]
Axis = tuple[float, float, float]

# Pitch axes point to the robot's right (-y) so that a positive hip pitch swings the thigh
# forward and a negative knee pitch bends the knee, the signs the leg IK uses.
PITCH: Axis = (0.0, -1.0, 0.0)
ROLL: Axis = (1.0, 0.0, 0.0)
YAW: Axis = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Joint:
    name: str
    servo_id: int
    bus: int
    servo_model: ServoModel
    axis: Axis
    range_deg: tuple[float, float]
    direction: int = 1  # +1: servo units grow with the joint angle, -1: mirrored mounting
    offset_units: int = 0  # servo position of the joint's zero minus 512 (assembly offset)

    def units_to_rad(self, units: float) -> float:
        return self.direction * (units - CENTRE_UNITS - self.offset_units) * UNIT_RAD

    def rad_to_units(self, angle: float) -> int:
        units = CENTRE_UNITS + self.offset_units + self.direction * angle / UNIT_RAD
        return int(min(MAX_UNITS, max(0, round(units))))


def _leg(side: str, first_id: int, bus: int) -> list[Joint]:
    mirror = 1 if side == "left" else -1
    # Mirrored assembly: the right leg's roll and yaw servos are mounted the other way round.
    return [
        Joint(f"{side}_hip_yaw", first_id, bus, "RX-64", YAW, (-45, 45), mirror),
        Joint(f"{side}_hip_roll", first_id + 1, bus, "RX-64", ROLL,
              (-25, 45) if side == "left" else (-45, 25), mirror),
        Joint(f"{side}_hip_pitch", first_id + 2, bus, "RX-64", PITCH, (-30, 130), 1),
        Joint(f"{side}_knee_pitch", first_id + 3, bus, "RX-64", PITCH, (-150, 0), 1),
        Joint(f"{side}_ankle_pitch", first_id + 4, bus, "RX-64", PITCH, (-80, 80), 1),
        Joint(f"{side}_ankle_roll", first_id + 5, bus, "RX-64", ROLL, (-30, 30), mirror),
    ]


def _arm(side: str, first_id: int, bus: int) -> list[Joint]:
    mirror = 1 if side == "left" else -1
    return [
        Joint(f"{side}_shoulder_pitch", first_id, bus, "RX-28", PITCH, (-150, 150), 1),
        Joint(f"{side}_shoulder_roll", first_id + 1, bus, "RX-28", ROLL,
              (-10, 150) if side == "left" else (-150, 10), mirror),
        Joint(f"{side}_elbow_pitch", first_id + 2, bus, "RX-28", PITCH, (-10, 140), 1),
    ]


# Bus 0 carries 10 servos (left leg, left arm, head pan), bus 1 the other 11.
JOINTS: tuple[Joint, ...] = (
    *_leg("left", 1, 0),
    *_arm("left", 7, 0),
    Joint("head_pan", 10, 0, "RX-28", YAW, (-120, 120), 1),
    *_leg("right", 11, 1),
    *_arm("right", 17, 1),
    Joint("head_tilt", 20, 1, "RX-28", PITCH, (-40, 60), 1),
    Joint("waist_yaw", 21, 1, "RX-28", YAW, (-60, 60), 1),
)

JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
BUS_COUNT = 2


def joint(name: str) -> Joint:
    for j in JOINTS:
        if j.name == name:
            return j
    raise KeyError(f"no joint named {name!r}")


def standing_pose(knee_bend_deg: float = 30.0) -> dict[str, float]:
    """Joint angles (rad) of the standing pose: knees slightly bent, feet flat, arms down.

    With equal thigh and shank a knee bend of 2b needs hip and ankle pitch b each to keep the
    torso upright over flat feet (the leg IK's beta).
    """
    b = math.radians(knee_bend_deg) / 2.0
    pose = {name: 0.0 for name in JOINT_NAMES}
    for side in ("left", "right"):
        pose[f"{side}_hip_pitch"] = b
        pose[f"{side}_knee_pitch"] = -2.0 * b
        pose[f"{side}_ankle_pitch"] = b
        pose[f"{side}_elbow_pitch"] = math.radians(20.0)
    pose["left_shoulder_roll"] = math.radians(8.0)
    pose["right_shoulder_roll"] = -math.radians(8.0)
    return pose


def pose_vector(pose: dict[str, float]) -> np.ndarray:
    """The pose as an array in JOINTS order (missing joints at 0)."""
    unknown = set(pose) - set(JOINT_NAMES)
    if unknown:
        raise KeyError(f"unknown joints: {sorted(unknown)}")
    return np.array([pose.get(name, 0.0) for name in JOINT_NAMES])
