"""The humanoid's extension of the PC protocol: motion commands (0x40-0x49) and their client.

The generic protocol (``protocol``) knows memory, parameters, log, status and streams; the
bundled humanoid firmware adds motion commands through its extension handler and announces them
with ``Capability.MOTION`` (docs/protocol.md, "Motion commands"). This module holds their
numbers and payload codecs (walk velocity in mm/s and mrad/s on the wire, head paths in 0.1
degree, the MOTION_STATE record) and ``HumanoidMotion``, the typed client over any request
engine: ``motion_for(target)`` gives one, or ``None`` for a link without motion commands.
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

from .engine import RequestEngine
from .errors import BadReply, ProtocolError
from .protocol import Capability, PayloadReader


class MotionCommand(enum.IntEnum):
    SELECT = 0x40
    WALK = 0x41
    STOP = 0x42
    SPECIAL_ACTION = 0x43
    SPECIAL_INFO = 0x44
    HEAD_PATH = 0x45
    TORQUE = 0x46
    CALIBRATE_GYRO = 0x47
    EMERGENCY_STOP = 0x48
    STATE = 0x49


class MotionModule(enum.IntEnum):
    NONE = 0
    STAND = 1
    WALK = 2
    SPECIAL = 3


class HeadPath(enum.IntEnum):
    NONE = 0
    LOOK_AT = 1
    SCAN = 2


class SupportFoot(enum.IntEnum):
    NONE = 0
    LEFT = 1
    RIGHT = 2
    BOTH = 3


SPECIAL_BY_NAME = 0xFF
_I16 = struct.Struct("<h")


def _i16(value: float, what: str) -> bytes:
    number = round(value)
    if not -32768 <= number <= 32767:
        raise ValueError(f"{what} {value} outside -32768..32767")
    return _I16.pack(number)


def encode_select(module: MotionModule | int) -> bytes:
    return bytes([int(MotionModule(module))])


def encode_walk(vx_m_s: float, vy_m_s: float, vyaw_rad_s: float) -> bytes:
    """Walk velocity in mm/s, mm/s and mrad/s on the wire."""
    for name, value in (("vx", vx_m_s), ("vy", vy_m_s), ("vyaw", vyaw_rad_s)):
        if not math.isfinite(value):
            raise ValueError(f"walk {name} must be finite, not {value}")
    return (_i16(vx_m_s * 1000.0, "vx (mm/s)") + _i16(vy_m_s * 1000.0, "vy (mm/s)")
            + _i16(vyaw_rad_s * 1000.0, "vyaw (mrad/s)"))


def decode_walk(payload: bytes) -> tuple[float, float, float]:
    if len(payload) != 6:
        raise ProtocolError(f"WALK reply of {len(payload)} bytes, expected 6")
    vx, vy, vyaw = struct.unpack("<hhh", payload)
    return vx / 1000.0, vy / 1000.0, vyaw / 1000.0


def encode_special_action(action: int | str) -> bytes:
    """By ID (0-254) or by name (ASCII, 1-32 characters)."""
    if isinstance(action, str):
        name = action.encode("ascii")
        if not 1 <= len(name) <= 32:
            raise ValueError(f"special action name {action!r} must have 1-32 characters")
        return bytes([SPECIAL_BY_NAME]) + name
    if not 0 <= action < SPECIAL_BY_NAME:
        raise ValueError(f"special action ID {action} outside 0..254")
    return bytes([action])


@dataclass(frozen=True)
class SpecialActionInfo:
    count: int
    action_id: int
    states: int
    name: str

    @classmethod
    def decode(cls, payload: bytes) -> SpecialActionInfo:
        r = PayloadReader(payload, "SPECIAL_INFO")
        count, action_id, states = r.u8(), r.u8(), r.u8()
        return cls(count, action_id, states, r.text8())


def encode_head_path(path: HeadPath | int, pan_deg: float = 0.0, tilt_deg: float = 0.0,
                     time_ms: int = 0) -> bytes:
    if not 0 <= time_ms <= 0xFFFF:
        raise ValueError(f"head path time {time_ms} ms outside 0..65535")
    return (bytes([int(HeadPath(path))]) + _i16(pan_deg * 10.0, "pan (0.1 deg)")
            + _i16(tilt_deg * 10.0, "tilt (0.1 deg)") + struct.pack("<H", time_ms))


def encode_calibrate_gyro(cycles: int) -> bytes:
    if not 1 <= cycles <= 3000:
        raise ValueError(f"gyro calibration over {cycles} cycles outside 1..3000")
    return struct.pack("<H", cycles)


@dataclass(frozen=True)
class MotionState:
    """The MOTION_STATE reply: modules, support foot, flags, walk command, counters."""

    active: int
    requested: int
    phase: int
    support: int
    estop: bool
    torque_on: bool
    reflex_active: bool
    calibrating: bool
    head_path: int
    special_playing: int  # 255 = none
    walk_velocity: tuple[float, float, float]  # m/s, m/s, rad/s as commanded
    reflex_triggers: int
    walk_steps: int
    gyro_bias: tuple[float, float, float]  # rad/s

    SIZE = 34

    @classmethod
    def decode(cls, payload: bytes) -> MotionState:
        if len(payload) < cls.SIZE:
            raise ProtocolError(f"MOTION_STATE reply of {len(payload)} bytes, expected {cls.SIZE}")
        (active, requested, phase, support, flags, head, special, _reserved, vx, vy, vyaw,
         triggers, steps, bx, by, bz) = struct.unpack_from("<8BhhhII3i", payload)
        return cls(active, requested, phase, support, bool(flags & 1), bool(flags & 2),
                   bool(flags & 4), bool(flags & 8), head, special,
                   (vx / 1000.0, vy / 1000.0, vyaw / 1000.0), triggers, steps,
                   (bx * 1e-6, by * 1e-6, bz * 1e-6))


class HumanoidMotion:
    """The humanoid's motion commands over one request engine; every call waits for its reply."""

    def __init__(self, engine: RequestEngine) -> None:
        self._engine = engine

    def _request(self, cmd: MotionCommand, data: bytes = b"") -> bytes:
        return self._engine.request(cmd, data)

    def _sized(self, cmd: MotionCommand, size: int, data: bytes = b"") -> bytes:
        """The reply to ``cmd``, which must be ``size`` bytes (else ``BadReply``)."""
        reply = self._request(cmd, data)
        if len(reply) != size:
            raise BadReply(f"MOTION_{cmd.name}" if cmd.name in ("SELECT", "STOP", "STATE")
                           else cmd.name, f"reply of {len(reply)} byte(s), expected {size}")
        return reply

    def select(self, module: MotionModule | int) -> tuple[int, int]:
        """Request a motion module; returns (active, requested) after the request."""
        reply = self._sized(MotionCommand.SELECT, 2, encode_select(module))
        return reply[0], reply[1]

    def walk(self, vx: float, vy: float = 0.0, vyaw: float = 0.0) -> tuple[float, float, float]:
        """Walk at vx, vy (m/s) and vyaw (rad/s); returns the velocity as clamped."""
        return decode_walk(self._request(MotionCommand.WALK, encode_walk(vx, vy, vyaw)))

    def stop(self) -> tuple[int, int]:
        """Stop walking and return to standing; returns (active, requested)."""
        reply = self._sized(MotionCommand.STOP, 2)
        return reply[0], reply[1]

    def special_action(self, action: int | str) -> int:
        """Play a built-in action by ID or name; returns its ID."""
        return self._sized(MotionCommand.SPECIAL_ACTION, 1, encode_special_action(action))[0]

    def special_action_info(self, action_id: int) -> SpecialActionInfo:
        return SpecialActionInfo.decode(
            self._request(MotionCommand.SPECIAL_INFO, bytes([action_id])))

    def head_path(self, path: HeadPath | int, pan_deg: float = 0.0, tilt_deg: float = 0.0,
                  time_ms: int = 500) -> int:
        return self._sized(MotionCommand.HEAD_PATH, 1,
                           encode_head_path(path, pan_deg, tilt_deg, time_ms))[0]

    def set_torque(self, on: bool) -> bool:
        return bool(self._sized(MotionCommand.TORQUE, 1, bytes([1 if on else 0]))[0])

    def calibrate_gyro(self, cycles: int = 100) -> None:
        """Start a gyro zero-rate calibration over ``cycles`` control cycles (keep still)."""
        self._sized(MotionCommand.CALIBRATE_GYRO, 0, encode_calibrate_gyro(cycles))

    def emergency_stop(self) -> None:
        """Torque off at once and no motion module until ``set_torque(True)``."""
        self._sized(MotionCommand.EMERGENCY_STOP, 0)

    def state(self) -> MotionState:
        return MotionState.decode(self._request(MotionCommand.STATE))


def motion_for(target: object) -> HumanoidMotion | None:
    """The motion client of a protocol target that announces ``Capability.MOTION``, else None."""
    if not isinstance(target, RequestEngine):
        return None
    if not target.hello.capabilities & Capability.MOTION:
        return None
    return HumanoidMotion(target)
