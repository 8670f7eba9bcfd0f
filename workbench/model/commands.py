"""The command bar's buttons as data: what each does and which firmware capability it needs.

A button is a ``CommandSpec``: a group, a label, a tooltip, the HELLO capability bit the
firmware must announce, and the action: a call of the ``Connection`` given the callback that
gets its outcome. The bar shows the specs whose capability the connected firmware has, so
adding a command is one entry here, not a new widget. ``SIMULATED_BODY`` commands act on the
simulated robot's body, not through the protocol: they are what a hand does to a real robot.
The controls that take values (walk velocity, special action, head path, push) are described
by ``WalkLimits``, ``PushSpec`` and the functions below, which the GUI calls with what the
user set.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .records import Capability, HeadPath, MotionModule, StatusRecord

if TYPE_CHECKING:
    from .connection import Connection, Done

Action = Callable[["Connection", "Done | None"], None]  # (connection, done) -> None


@dataclass(frozen=True)
class CommandSpec:
    group: str
    label: str
    tooltip: str
    capability: Capability
    action: Action
    done: str  # the status message after it worked
    danger: bool = False  # drawn to stand out (emergency stop)


def mapped(done: Done | None, then: Callable[[Any], Any]) -> Done | None:
    """``done`` with the result turned by ``then`` first (errors pass as they are)."""
    if done is None:
        return None

    def finished(result: Any, error: BaseException | None) -> None:
        done(None if error is not None else then(result), error)

    return finished


def status_text(record: StatusRecord) -> str:
    return (f"cycle {record.cycle_counter}, last cycle {record.last_cycle_ns / 1000:.1f} µs, "
            f"{record.overruns} overruns, up {record.uptime_ms / 1000:.1f} s")


def modules_text(modules: tuple[int, int]) -> str:
    active, requested = modules
    return (f"active {MotionModule(active).name.lower()}, "
            f"requested {MotionModule(requested).name.lower()}")


def walk_text(velocity: tuple[float, float, float]) -> str:
    return (f"vx {velocity[0]:+.2f} m/s, vy {velocity[1]:+.2f} m/s, "
            f"vyaw {velocity[2]:+.2f} rad/s")


def _select(module: MotionModule) -> Action:
    return lambda c, done: c.select_module(module, mapped(done, modules_text))


COMMANDS: tuple[CommandSpec, ...] = (
    CommandSpec("Firmware", "Status now", "ask the firmware for its status record at once",
                Capability.STATUS, lambda c, done: c.status(mapped(done, status_text)),
                "status"),
    CommandSpec("Parameters", "Save to storage", "write every persistent parameter to the "
                "target's storage", Capability.PARAMETERS,
                lambda c, done: c.save_params(done), "parameters saved to the target's storage"),
    CommandSpec("Parameters", "Load from storage", "restore the parameters saved in the target's "
                "storage", Capability.PARAMETERS, lambda c, done: c.load_params(done),
                "parameters loaded from the target's storage"),
    CommandSpec("Parameters", "Defaults", "reset every parameter to its default",
                Capability.PARAMETERS, lambda c, done: c.default_params(done),
                "parameters reset to defaults"),
    CommandSpec("Robot", "Emergency stop", "torque off at once; no motion until torque on",
                Capability.MOTION, lambda c, done: c.emergency_stop(done), "emergency stop",
                danger=True),
    CommandSpec("Robot", "Torque on", "servos hold; also ends an emergency stop",
                Capability.MOTION, lambda c, done: c.set_torque(True, done), "torque on"),
    CommandSpec("Robot", "Torque off", "servos limp", Capability.MOTION,
                lambda c, done: c.set_torque(False, done), "torque off"),
    CommandSpec("Robot", "Calibrate gyro", "average the gyro's zero rate over 100 cycles "
                "(keep the robot still)", Capability.MOTION,
                lambda c, done: c.calibrate_gyro(done, 100), "gyro calibration started"),
    CommandSpec("Motion", "Stand", "request the stand module", Capability.MOTION,
                _select(MotionModule.STAND), "stand"),
    CommandSpec("Motion", "Walk module", "request the walk module (at the set velocity)",
                Capability.MOTION, _select(MotionModule.WALK), "walk"),
    CommandSpec("Motion", "Stop", "velocity to zero and back to standing after the last steps",
                Capability.MOTION, lambda c, done: c.stop_motion(done), "stopping"),
    CommandSpec("Simulated body", "Reset standing", "put the body back on its feet, standing",
                Capability.SIMULATED_BODY, lambda c, done: c.reset_body(done),
                "body reset to standing"),
    CommandSpec("Simulated body", "Lay on front", "put the body lying on its front",
                Capability.SIMULATED_BODY, lambda c, done: c.lay_body("front", done),
                "body laid on its front"),
    CommandSpec("Simulated body", "Lay on back", "put the body lying on its back",
                Capability.SIMULATED_BODY, lambda c, done: c.lay_body("back", done),
                "body laid on its back"),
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
    return lambda c, done: c.walk(vx, vy, vyaw, mapped(done, walk_text))


def play_special(name: str) -> Action:
    return lambda c, done: c.play_special(name, done)


def head_path(path: HeadPath, pan_deg: float = 0.0, tilt_deg: float = 0.0,
              time_ms: int = 500) -> Action:
    return lambda c, done: c.head_path(path, done, pan_deg, tilt_deg, time_ms)


#: The window's default push, in N·s (the one unit of a push in the window): a shove the
#: standing robot catches; 4 N·s over 0.1 s fells it.
DEFAULT_PUSH_NS = 1.0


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
        return lambda c, done: c.push(self, done)
