"""The command bar's buttons as data: what each does and which firmware capability it needs.

A button is a ``CommandSpec``: a group, a label, a tooltip, the HELLO capability bit the
firmware must announce, and the action run on the link worker with the live ``LinkInfo`` and
``Target``. The bar shows the specs whose capability the connected firmware has, so adding a
command is one entry here, not a new widget. ``SIMULATED_BODY`` commands act on the simulated
robot's body (``LinkInfo.robot``), not through the protocol: they are what a hand does to a
real robot. The controls that take values (walk velocity, special action, head path, push)
are described by ``WalkLimits``, ``PushSpec`` and the functions below, which the GUI calls
with what the user set.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from firmware_bridge.protocol import Capability, HeadPath, MotionModule
from firmware_bridge.target import Target

Action = Callable[[Any, Target], Any]  # (LinkInfo, Target) -> result


@dataclass(frozen=True)
class CommandSpec:
    group: str
    label: str
    tooltip: str
    capability: Capability
    action: Action
    done: str  # the status message after it worked
    danger: bool = False  # drawn to stand out (emergency stop)


def _on_target(method: Callable[[Target], Any]) -> Action:
    return lambda info, target: method(target)


def _status_now(info: Any, target: Target) -> str:
    record = target.status()
    return (f"cycle {record.cycle_counter}, last cycle {record.last_cycle_ns / 1000:.1f} µs, "
            f"{record.overruns} overruns, up {record.uptime_ms / 1000:.1f} s")


def body(info: Any) -> Any:
    """The simulated robot behind the link; ``ValueError`` when the target has none."""
    robot = getattr(info, "robot", None)
    if robot is None:
        raise ValueError("this target has no simulated body")
    return robot


def _select(module: MotionModule) -> Action:
    def run(info: Any, target: Target) -> str:
        active, requested = target.select_module(module)
        return (f"active {MotionModule(active).name.lower()}, "
                f"requested {MotionModule(requested).name.lower()}")
    return run


def _lay(on: str) -> Action:
    return lambda info, target: body(info).lay(on)


COMMANDS: tuple[CommandSpec, ...] = (
    CommandSpec("Firmware", "Status now", "ask the firmware for its status record at once",
                Capability.STATUS, _status_now, "status"),
    CommandSpec("Parameters", "Save to storage", "write every persistent parameter to the "
                "target's storage", Capability.PARAMETERS, _on_target(Target.param_save),
                "parameters saved to the target's storage"),
    CommandSpec("Parameters", "Load from storage", "restore the parameters saved in the target's "
                "storage", Capability.PARAMETERS, _on_target(Target.param_load),
                "parameters loaded from the target's storage"),
    CommandSpec("Parameters", "Defaults", "reset every parameter to its default",
                Capability.PARAMETERS, _on_target(Target.param_defaults),
                "parameters reset to defaults"),
    CommandSpec("Robot", "Emergency stop", "torque off at once; no motion until torque on",
                Capability.MOTION, _on_target(Target.emergency_stop), "emergency stop",
                danger=True),
    CommandSpec("Robot", "Torque on", "servos hold; also ends an emergency stop",
                Capability.MOTION, lambda info, target: target.set_torque(True), "torque on"),
    CommandSpec("Robot", "Torque off", "servos limp", Capability.MOTION,
                lambda info, target: target.set_torque(False), "torque off"),
    CommandSpec("Robot", "Calibrate gyro", "average the gyro's zero rate over 100 cycles "
                "(keep the robot still)", Capability.MOTION,
                lambda info, target: target.calibrate_gyro(100), "gyro calibration started"),
    CommandSpec("Motion", "Stand", "request the stand module", Capability.MOTION,
                _select(MotionModule.STAND), "stand"),
    CommandSpec("Motion", "Walk module", "request the walk module (at the set velocity)",
                Capability.MOTION, _select(MotionModule.WALK), "walk"),
    CommandSpec("Motion", "Stop", "velocity to zero and back to standing after the last steps",
                Capability.MOTION, _on_target(Target.stop_motion), "stopping"),
    CommandSpec("Simulated body", "Reset standing", "put the body back on its feet, standing",
                Capability.SIMULATED_BODY, lambda info, target: body(info).reset_standing(),
                "body reset to standing"),
    CommandSpec("Simulated body", "Lay on front", "put the body lying on its front",
                Capability.SIMULATED_BODY, _lay("front"), "body laid on its front"),
    CommandSpec("Simulated body", "Lay on back", "put the body lying on its back",
                Capability.SIMULATED_BODY, _lay("back"), "body laid on its back"),
)


def available(capabilities: Capability | int) -> list[CommandSpec]:
    """The commands a firmware announcing ``capabilities`` supports, in bar order."""
    return [spec for spec in COMMANDS if Capability(capabilities) & spec.capability]


@dataclass(frozen=True)
class WalkLimits:
    """Slider ranges of the walk controls: a kid-size robot's useful speeds, inside the
    protocol's clamp (±1 m/s, ±4 rad/s)."""

    vx: float = 0.30  # m/s
    vy: float = 0.15  # m/s
    vyaw: float = 1.0  # rad/s
    pad_fraction: float = 0.5  # a direction-pad press asks for this share of the range

    def clamp(self, vx: float, vy: float, vyaw: float) -> tuple[float, float, float]:
        return (max(-self.vx, min(self.vx, vx)), max(-self.vy, min(self.vy, vy)),
                max(-self.vyaw, min(self.vyaw, vyaw)))

    def pad(self, forward: int, left: int, turn: int) -> tuple[float, float, float]:
        """The velocity of a direction-pad button: each of -1, 0, 1 per axis."""
        f = self.pad_fraction
        return forward * self.vx * f, left * self.vy * f, turn * self.vyaw * f


def walk(vx: float, vy: float, vyaw: float) -> Action:
    return lambda info, target: target.walk(vx, vy, vyaw)


def special_action_names(target: Target) -> list[str]:
    """The names of the firmware's built-in actions, in ID order, asked from the firmware."""
    first = target.special_action_info(0)
    names = [first.name]
    names.extend(target.special_action_info(i).name for i in range(1, first.count))
    return names


def play_special(name: str) -> Action:
    return lambda info, target: target.special_action(name)


def head_path(path: HeadPath, pan_deg: float = 0.0, tilt_deg: float = 0.0,
              time_ms: int = 500) -> Action:
    return lambda info, target: target.head_path(path, pan_deg, tilt_deg, time_ms)


@dataclass(frozen=True)
class PushSpec:
    """A push of the simulated torso: ``direction_deg`` 0 from behind (towards the robot's
    front after a reset), 90 towards its left; an impulse of ``strength_ns`` newton-seconds
    delivered over ``duration_s``, the force building up linearly over the first ``rise_s``
    (a hand leaning on the robot) and then holding."""

    direction_deg: float
    strength_ns: float
    duration_s: float = 0.1
    rise_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.strength_ns >= 0.0:
            raise ValueError(f"push strength must be non-negative, not {self.strength_ns}")
        if not self.duration_s > 0.0:
            raise ValueError(f"push duration must be positive, not {self.duration_s}")
        if not 0.0 <= self.rise_s <= self.duration_s:
            raise ValueError(f"push build-up must be between 0 and its duration "
                             f"({self.duration_s:g} s), not {self.rise_s:g} s")

    @property
    def force_n(self) -> float:
        """The force once built up: the impulse over the push's effective length."""
        return self.strength_ns / (self.duration_s - self.rise_s / 2.0)

    def action(self) -> Action:
        force = self.force_n
        return lambda info, target: body(info).push(force, self.direction_deg, self.duration_s,
                                                    rise_s=self.rise_s)
