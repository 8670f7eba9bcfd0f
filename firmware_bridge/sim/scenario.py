"""Scripted runs of the simulated robot: a timeline of actions, then metrics from ground truth.

A :class:`Scenario` is a duration, actions at given simulated times and optional expectations
on the metrics. Actions are protocol requests (``param``: a parameter write; ``torque``: the
``fw_flags.torque_on`` bit, by masked write) and disturbances of the body (``push``, ``reset``
to standing, ``lay`` on front or back). The run is headless and as fast as the CPU allows:
firmware and body advance in 10 ms cycles and requests go in through :class:`DirectLink` at
the exact instant, so a seed fixes the whole trajectory. Metrics come from the simulator's
ground truth (never from firmware memory) sampled every cycle, plus the firmware's own overrun
count and the status queries the servos answered.

Scenario files are TOML::

    name = "side push"
    seconds = 4.0
    [[actions]]
    at = 1.0
    push = { force_n = 20.0, direction_deg = 90.0, duration_s = 0.1 }
    [[actions]]
    at = 2.0
    param = { name = "robot.adc_lpf_p", value = 40 }
    [expect]
    fell = false
    max_tilt_deg = { max = 20.0 }

A push may also take ``elevation_deg`` (the force tilted up from the horizontal) and
``rise_s`` (the force builds up linearly over that time, then holds: a hand leaning on the
robot). Other actions: ``torque = false``, ``reset = true``, ``lay = "front"``, motion commands
``walk = { vx = 0.1, vy = 0.0, vyaw = 0.0 }`` (m/s, rad/s), ``stop = true`` (walk to a
standstill, then stand) and ``special = "kick_left"`` (a special action by name).
``metrics = [...]`` names the metrics a text report shows (all by default; JSON always has
all). Besides ground truth, some metrics come from the firmware, read at every cycle as the
workbench would: ``head_reflex_time_s`` (the first head-reflex trigger, from the
``MOTION_STATE`` trigger counter; ``reflex_triggers`` counts them) and ``max_joint_accel``
(rad/s^2, the largest second difference of the legs' and arms' servo targets,
``motion_out.joint_target``, over the run; ``max_motion_accel`` the same of the active motion
module's own targets, ``motion_targets``, before balance adds its corrections).
``displacement_m`` is the torso's move [x, y] in the world frame (the robot starts facing +x),
``distance_m`` its length; ``min_height_m`` the lowest the pelvis came. ``turned_deg`` is the
heading change counted through every turn (720 after two full turns counter-clockwise),
``heading_change_deg`` the same wrapped to +-180. ``falls`` lists, for every part of the run
between ``reset``/``lay``/``push`` actions in which the robot fell, when it fell, when torso,
pelvis or head first touched the ground (``impact_s``) and when the head reflex first fired
(``reflex_s``); ``reflex_before_impact`` says whether the reflex fired no later than the impact
in every fall that reached the ground, ``min_reflex_lead_s`` by how much at least (both None
without such a fall). ``upright_s`` is how long the robot has been standing upright (torso tilt
below 25 degrees, pelvis above 0.2 m) at the end of the run.
"""

from __future__ import annotations

import math
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RemoteError
from ..protocol import MotionCommand, MotionState, encode_special_action, encode_walk
from ..simbody import JOINT_NAMES
from .direct import DirectLink
from .headless import headless_robot
from .robot import SimRobot
from .symbols import FirmwareSymbols

CYCLE_US = 10_000
ACTION_KINDS = ("push", "param", "torque", "reset", "lay", "walk", "stop", "special")
METRICS = (
    "fell",
    "fall_time_s",
    "max_tilt_deg",
    "distance_m",
    "displacement_m",
    "min_height_m",
    "heading_change_deg",
    "turned_deg",
    "gyro_rms",
    "head_reflex_time_s",
    "reflex_triggers",
    "impact_time_s",
    "upright_s",
    "max_joint_accel",
    "max_motion_accel",
    "falls",
    "reflex_before_impact",
    "min_reflex_lead_s",
    "overruns",
    "status_queries_per_cycle",
    "realtime_factor",
)


class ScenarioError(ValueError):
    """A scenario that cannot be read or run as written."""


@dataclass(frozen=True)
class Action:
    at_s: float
    kind: str
    value: Any


@dataclass(frozen=True)
class Scenario:
    name: str
    seconds: float
    actions: tuple[Action, ...] = ()
    description: str = ""
    expect: dict[str, Any] = field(default_factory=dict)
    metrics: tuple[str, ...] = METRICS


def _push(at: float, force_n: float, direction_deg: float, duration_s: float,
          rise_s: float = 0.0) -> Action:
    push = {"force_n": force_n, "direction_deg": direction_deg, "duration_s": duration_s}
    if rise_s:
        push["rise_s"] = rise_s
    return Action(at, "push", push)


def _walk(at: float, vx: float = 0.0, vy: float = 0.0, vyaw: float = 0.0) -> Action:
    return Action(at, "walk", {"vx": vx, "vy": vy, "vyaw": vyaw})


def _fall_matrix() -> tuple[Action, ...]:
    """Pushes to the front, left, back and right at three strengths (4, 8 and 16 N s, every
    one enough to topple the robot), each followed by a reset to standing. 2 s after the reset
    the next push comes: time for the head reflex to release and the attitude filter to settle,
    so that every fall is judged on its own trigger."""
    actions = []
    at = 0.5
    for direction in (0.0, 90.0, 180.0, 270.0):
        for force in FALL_MATRIX_FORCES_N:
            actions += [_push(at, force, direction, 0.2), Action(at + 2.0, "reset", True)]
            at += 4.0
    return tuple(actions)


FALL_MATRIX_FORCES_N = (20.0, 40.0, 80.0)
PUSH_WALKING_FORCE_N = 8.5  # for 0.1 s
# A side push while walking, from the robot's right, for 0.1 s, at an instant of the gait
# where it topples the robot without balance. Measured at that instant on seeds 0-4
# (impulses 0.3-2.0 N s in 0.1 steps): without balance it falls from 0.5 N s up, with
# balance it walks on up to 1.5 N s, so 0.8 N s has a margin either way. At other instants
# of the gait both fall, or neither does (bench/push_recovery.py counts them).
PUSH_SIDE_WALKING_FORCE_N = 8.0
PUSH_SIDE_WALKING_AT_S = 3.25
# A hand leaning on the standing robot's side: from its right, building up over 2 s and held
# for 2 s more (22.5 N s in all). A short shove of the standing robot is caught by the feet
# alone about as well as physics allows (see the README), so this is the side push balance
# is for while standing: the lean (lean.h) moves the body over the feet against it.
# Measured (bench/lean_threshold.py, seeds 0-1, both sides): without balance it stands up to
# 5.7 N, with balance up to 8.0-9.7 N; at 7.5 N, seeds 0-4 from both sides stood (tilt < 4
# degrees) with balance and fell without.
PUSH_SIDE_STANDING_FORCE_N = 7.5
PUSH_SIDE_STANDING_RISE_S = 2.0
PUSH_SIDE_STANDING_DURATION_S = 4.0

# The walk-zigzag timeline: forward-left and forward-right in turn, a change every 2 s.
_ZIGZAG = tuple(_walk(0.5 + 2.0 * i, 0.12, 0.06 if i % 2 else -0.06) for i in range(10))

# reflex-false-alarms: a minute of everything but falling.
_BUSY_MINUTE = (
    _walk(0.5, 0.15), _walk(12.0, 0.05, 0.0, 0.4), _walk(20.0, 0.0, 0.08),
    _walk(26.0, -0.08), Action(31.0, "stop", True), Action(34.0, "special", "kick_left"),
    Action(38.0, "special", "kick_right"), _walk(42.0, 0.0, 0.0, -0.5),
    _walk(49.0, 0.12, -0.05), Action(56.0, "stop", True),
)

BUILTIN = {
    "stand": Scenario(
        "stand", 10.0, (),
        "10 s holding the standing pose, nobody touching it: must not fall",
        {"fell": False},
    ),
    "topple": Scenario(
        "topple", 5.0,
        (Action(1.0, "push", {"force_n": 40.0, "direction_deg": 0.0, "duration_s": 0.2}),),
        # The standing pose takes about 2 N s (10 N for 0.2 s) before it goes over.
        "an 8 N s push forward at 1 s, four times what the standing pose takes: must fall",
        {"fell": True},
    ),
    "walk-forward": Scenario(
        "walk-forward", 20.0, (_walk(0.5, 0.15),),
        "walk forward at 0.15 m/s: at least 2 m in 20 s without falling",
        {"fell": False, "distance_m": {"min": 2.0}, "overruns": 0},
    ),
    "walk-sideways": Scenario(
        "walk-sideways", 20.0, (_walk(0.5, 0.0, 0.1),),
        "walk to the left at 0.1 m/s: at least 1 m in 20 s, facing forward, without falling",
        {"fell": False, "distance_m": {"min": 1.0}, "heading_change_deg": {"min": -30.0,
                                                                           "max": 30.0},
         "overruns": 0},
    ),
    "turn": Scenario(
        "turn", 11.0, (_walk(0.5, 0.0, 0.0, 0.5), Action(8.2, "stop", True)),
        "turn in place at 0.5 rad/s, stop after 180 degrees: 160-200 degrees turned, the "
        "torso within 0.15 m of where it started, no fall",
        {"fell": False, "turned_deg": {"min": 160.0, "max": 200.0},
         "distance_m": {"max": 0.15}, "overruns": 0},
    ),
    "walk-zigzag": Scenario(
        "walk-zigzag", 20.0, _ZIGZAG,
        "walk forward, the direction swinging 27 degrees left and right every 2 s: no fall, "
        "and no jerks: the walk's joint targets below 500 rad/s^2 (a step of 0.05 rad in one "
        "cycle), the servo targets with balance below 3000 rad/s^2",
        {"fell": False, "max_motion_accel": {"max": 500.0}, "max_joint_accel": {"max": 3000.0},
         "overruns": 0},
    ),
    "push-walking": Scenario(
        "push-walking", 7.0,
        (_walk(0.5, 0.15), _push(4.0, PUSH_WALKING_FORCE_N, 180.0, 0.1)),
        "walking forward at 0.15 m/s, a 0.85 N s push from the front at 4 s: with balance on the "
        "robot must walk on (with balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "push-side-walking": Scenario(
        "push-side-walking", 7.0,
        (_walk(0.5, 0.15), _push(PUSH_SIDE_WALKING_AT_S, PUSH_SIDE_WALKING_FORCE_N, 90.0, 0.1)),
        "walking forward at 0.15 m/s, a 0.8 N s push from the right side at 3.25 s: with "
        "balance on the robot must walk on (with balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "push-side-standing": Scenario(
        "push-side-standing", 10.0,
        (_push(3.0, PUSH_SIDE_STANDING_FORCE_N, 90.0, PUSH_SIDE_STANDING_DURATION_S,
               PUSH_SIDE_STANDING_RISE_S),),
        "standing, a push from the right side at 3 s that builds up to 7.5 N over 2 s and holds "
        "for 2 s more (22.5 N s): with balance on the robot leans into it and stands (with "
        "balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "fall-matrix": Scenario(
        "fall-matrix", 4.0 * 12, _fall_matrix(),
        "pushes to front, left, back and right at 4, 8 and 16 N s, each toppling the robot: the "
        "head reflex must fire before the impact in every fall",
        {"reflex_before_impact": True, "reflex_triggers": 12, "overruns": 0},
    ),
    "kick-left": Scenario(
        "kick-left", 5.0, (Action(0.5, "special", "kick_left"),),
        "kick with the left foot from standing: no fall, standing upright at the end",
        {"fell": False, "upright_s": {"min": 2.0}, "overruns": 0},
    ),
    "kick-right": Scenario(
        "kick-right", 5.0, (Action(0.5, "special", "kick_right"),),
        "kick with the right foot from standing: no fall, standing upright at the end",
        {"fell": False, "upright_s": {"min": 2.0}, "overruns": 0},
    ),
    "crouch": Scenario(
        "crouch", 5.0, (Action(0.5, "special", "crouch"), Action(3.0, "stop", True)),
        "crouch, then stand again: no fall",
        {"fell": False, "upright_s": {"min": 4.0}, "overruns": 0},
    ),
    # Lying counts as fallen, so "fell" is left out: getting up shows in upright_s instead.
    "standup-front": Scenario(
        "standup-front", 13.0,
        (Action(0.5, "lay", "front"), Action(1.5, "special", "standup_front"),
         Action(7.0, "stop", True)),
        "lying on the front, settle 1 s, stand up (standup_front), then stand: upright for "
        "the last 5 s",
        {"upright_s": {"min": 5.0}, "overruns": 0},
    ),
    "standup-back": Scenario(
        "standup-back", 15.0,
        (Action(0.5, "lay", "back"), Action(1.5, "special", "standup_back"),
         Action(9.0, "stop", True)),
        "lying on the back, settle 1 s, stand up (standup_back), then stand: upright for "
        "the last 5 s",
        {"upright_s": {"min": 5.0}, "overruns": 0},
    ),
    "reflex-false-alarms": Scenario(
        "reflex-false-alarms", 60.0, _BUSY_MINUTE,
        "a minute of walking forward, turning, sideways, backward and kicking with both feet: "
        "the head reflex must never fire, and the robot never fall",
        {"fell": False, "reflex_triggers": 0, "overruns": 0},
    ),
}


# --- reading ----------------------------------------------------------------------------------


def load(spec: str) -> Scenario:
    """A built-in scenario by name, or a TOML scenario file by path."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(
            f"no built-in scenario {spec!r} (built-ins: {', '.join(BUILTIN)}) and no such file"
        )
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"{path}: {exc}") from exc
    return parse(document, default_name=path.stem)


def parse(document: dict[str, Any], default_name: str = "scenario") -> Scenario:
    """A scenario from a parsed TOML document; ``ScenarioError`` says what is wrong."""
    unknown = set(document) - {"name", "description", "seconds", "actions", "expect", "metrics"}
    if unknown:
        raise ScenarioError(f"unknown scenario keys: {', '.join(sorted(unknown))}")
    seconds = document.get("seconds", 5.0)
    if not isinstance(seconds, int | float) or isinstance(seconds, bool) or not (
            0 < seconds <= 3600):
        raise ScenarioError(f"seconds must be a number in (0, 3600], not {seconds!r}")
    actions = tuple(_parse_action(i, a) for i, a in enumerate(document.get("actions", [])))
    expect = document.get("expect", {})
    if not isinstance(expect, dict) or set(expect) - set(METRICS):
        raise ScenarioError(f"expect must map metric names ({', '.join(METRICS)}) to values")
    metrics = document.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or set(metrics) - set(METRICS):
        raise ScenarioError(f"metrics must be a list of: {', '.join(METRICS)}")
    return Scenario(str(document.get("name", default_name)), float(seconds),
                    tuple(sorted(actions, key=lambda a: a.at_s)),
                    str(document.get("description", "")), dict(expect), tuple(metrics))


def _parse_action(index: int, table: Any) -> Action:
    where = f"action {index + 1}"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table with 'at' and one action")
    at = table.get("at")
    if not isinstance(at, int | float) or isinstance(at, bool) or at < 0:
        raise ScenarioError(f"{where}: 'at' must be a time in seconds >= 0, not {at!r}")
    kinds = [k for k in table if k != "at"]
    if len(kinds) != 1 or kinds[0] not in ACTION_KINDS:
        raise ScenarioError(f"{where}: needs exactly one of {', '.join(ACTION_KINDS)}")
    kind = kinds[0]
    value = table[kind]
    if kind == "push":
        if not isinstance(value, dict) or "force_n" not in value or set(value) - {
                "force_n", "direction_deg", "duration_s", "elevation_deg", "rise_s"}:
            raise ScenarioError(f"{where}: push = {{ force_n, direction_deg, duration_s, "
                                "elevation_deg, rise_s }} (force_n required)")
        if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                   for v in value.values()):
            raise ScenarioError(f"{where}: push values must be numbers")
        if not 0.0 <= value.get("rise_s", 0.0) <= value.get("duration_s", 0.1):
            raise ScenarioError(f"{where}: push rise_s must be between 0 and duration_s")
    elif kind == "param":
        if not isinstance(value, dict) or set(value) != {"name", "value"}:
            raise ScenarioError(f"{where}: param = {{ name = \"...\", value = ... }}")
    elif kind in ("torque", "reset"):
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: {kind} must be true or false")
    elif kind == "lay" and value not in ("front", "back"):
        raise ScenarioError(f"{where}: lay must be \"front\" or \"back\"")
    elif kind == "walk":
        if not isinstance(value, dict) or not value or set(value) - {"vx", "vy", "vyaw"} or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in value.values()):
            raise ScenarioError(f"{where}: walk = {{ vx, vy, vyaw }} (m/s, m/s, rad/s numbers)")
    elif kind == "stop" and value is not True:
        raise ScenarioError(f"{where}: stop must be true")
    elif kind == "special" and not (isinstance(value, str) and 1 <= len(value) <= 32
                                    and value.isascii()):
        raise ScenarioError(f"{where}: special must be an action name (1-32 ASCII characters)")
    return Action(float(at), kind, value)


# --- running ----------------------------------------------------------------------------------


@dataclass
class ScenarioResult:
    scenario: Scenario
    seed: int
    seconds: float
    metrics: dict[str, Any]
    checks: list[dict[str, Any]]
    states: np.ndarray | None = None  # one row per cycle when recorded

    @property
    def passed(self) -> bool:
        return all(c["ok"] for c in self.checks)

    def as_json(self) -> dict[str, Any]:
        return {"scenario": self.scenario.name, "seed": self.seed, "seconds": self.seconds,
                **self.metrics, "checks": self.checks, "passed": self.passed}


UPRIGHT_TILT_DEG = 25.0
UPRIGHT_HEIGHT_M = 0.2
# Joints whose target accelerations count: the head is left out, since the head reflex moves
# it to the safe pose at once by design.
_ACCEL_JOINTS = [i for i, name in enumerate(JOINT_NAMES) if not name.startswith("head")]


class _Metrics:
    """Accumulates ground truth once per cycle."""

    def __init__(self, robot: SimRobot) -> None:
        truth = robot.ground_truth()
        self.pelvis = robot.world.model.body("pelvis").id
        self.heading = robot.world.heading_deg
        self.turned = 0.0
        self.upright_since: float | None = 0.0 if self._upright(robot) else None
        self.min_height = float(robot.world.data.xpos[self.pelvis][2])
        self.reflex_time: float | None = None
        self.reflex_triggers0: int | None = None
        self.reflex_triggers = 0
        self.targets: list[np.ndarray] = []
        self.module_targets: list[np.ndarray] = []
        self.trigger_times: list[float] = []
        self.episodes: list[dict[str, float | None]] = [self._episode(0.0)]
        self.start_xy = np.array(truth.torso_position[:2])
        self.start_heading = robot.world.heading_deg
        self.max_tilt = truth.tilt_deg
        self.gyro_sq_sum = 0.0
        self.samples = 0
        self.fall_time: float | None = None
        self.impact_time: float | None = None

    @staticmethod
    def _episode(start_s: float) -> dict[str, float | None]:
        return {"start_s": start_s, "fall_s": None, "impact_s": None, "reflex_s": None}

    def new_episode(self, now_s: float) -> None:
        """A ``reset``, ``lay`` or ``push``: a new part of the run (a reset or lay also
        restarts the world's fall and impact times)."""
        self.episodes.append(self._episode(now_s))

    def sample(self, robot: SimRobot) -> None:
        # The cheap parts of the ground truth only: this runs every cycle.
        world = robot.world
        self.max_tilt = max(self.max_tilt, world.tilt_deg)
        rate = np.degrees(world.data.sensordata[:3])
        self.gyro_sq_sum += float(rate @ rate)
        self.samples += 1
        if self.fall_time is None and world.fall_time_s is not None:
            self.fall_time = world.fall_time_s
        if self.impact_time is None and world.impact_time_s is not None:
            self.impact_time = world.impact_time_s
        episode = self.episodes[-1]
        if episode["fall_s"] is None and world.fall_time_s is not None:
            episode["fall_s"] = round(world.fall_time_s, 4)
        if episode["impact_s"] is None and world.impact_time_s is not None:
            episode["impact_s"] = round(world.impact_time_s, 4)
        self.min_height = min(self.min_height, float(world.data.xpos[self.pelvis][2]))
        heading = world.heading_deg
        self.turned += (heading - self.heading + 180.0) % 360.0 - 180.0
        self.heading = heading
        if not self._upright(robot):
            self.upright_since = None
        elif self.upright_since is None:
            self.upright_since = float(world.data.time)

    def _upright(self, robot: SimRobot) -> bool:
        world = robot.world
        return (world.tilt_deg < UPRIGHT_TILT_DEG
                and float(world.data.xpos[self.pelvis][2]) > UPRIGHT_HEIGHT_M)

    def sample_firmware(self, link: DirectLink, targets_address: int, module_address: int,
                        now_s: float) -> None:
        triggers = MotionState.decode(link.request(MotionCommand.STATE)).reflex_triggers
        if self.reflex_triggers0 is None:
            self.reflex_triggers0 = triggers
        if triggers - self.reflex_triggers0 > self.reflex_triggers:
            self.trigger_times.append(now_s)
            if self.episodes[-1]["reflex_s"] is None:
                self.episodes[-1]["reflex_s"] = round(now_s, 4)
        self.reflex_triggers = triggers - self.reflex_triggers0
        if self.reflex_time is None and self.reflex_triggers > 0:
            self.reflex_time = now_s
        for address, into in ((targets_address, self.targets),
                              (module_address, self.module_targets)):
            raw = link.read_memory(address, 4 * len(JOINT_NAMES))
            into.append(np.frombuffer(raw, dtype="<f4")[_ACCEL_JOINTS].astype(float))

    @staticmethod
    def max_accel(targets: list[np.ndarray]) -> float:
        if len(targets) < 3:
            return 0.0
        t = np.array(targets)
        accel = np.abs(t[2:] - 2.0 * t[1:-1] + t[:-2]) / (CYCLE_US / 1e6) ** 2
        return float(accel.max())


def run(scenario: Scenario, *, seed: int = 0, seconds: float | None = None,
        record_states: bool = False, library_path: Path | None = None,
        on_cycle: Callable[[SimRobot], None] | None = None) -> ScenarioResult:
    """Run a scenario headless on a fresh simulated robot; ``on_cycle(robot)`` is called after
    every cycle (to watch more than the metrics)."""
    duration = scenario.seconds if seconds is None else seconds
    if not duration > 0:
        raise ScenarioError(f"seconds must be positive, not {duration}")
    with headless_robot(library_path, seed) as (robot, link):
        return _run(scenario, robot, link, robot.library.path, seed, duration, record_states,
                    on_cycle)


def _run(scenario: Scenario, robot: SimRobot, link: DirectLink, elf: Path, seed: int,
         duration: float, record_states: bool,
         on_cycle: Callable[[SimRobot], None] | None) -> ScenarioResult:
    symbols = FirmwareSymbols(elf, link.hello)
    targets_address = symbols.address("motion_out")
    module_address = symbols.address("motion_targets")
    cycles = round(duration * 1e6 / CYCLE_US)
    pending = [a for a in scenario.actions if a.at_s < duration]
    metrics = _Metrics(robot)
    states = []
    wall0 = time.perf_counter()
    for cycle in range(cycles):
        now_s = cycle * CYCLE_US / 1e6
        while pending and pending[0].at_s <= now_s + 1e-9:
            action = pending.pop(0)
            _apply(action, robot, link, symbols)
            if action.kind in ("reset", "lay", "push") and cycle > 0:
                metrics.new_episode(now_s)
        robot.advance_us(CYCLE_US)
        metrics.sample(robot)
        # The firmware's time is the end of this cycle.
        metrics.sample_firmware(link, targets_address, module_address,
                                (cycle + 1) * CYCLE_US / 1e6)
        if record_states:
            states.append(robot.world.state_vector())
        if on_cycle is not None:
            on_cycle(robot)
    wall = time.perf_counter() - wall0
    replies = sum(bus.stats.replies for bus in robot.world.buses)
    truth = robot.ground_truth()
    heading = (robot.world.heading_deg - metrics.start_heading + 180.0) % 360.0 - 180.0
    falls = [e for e in metrics.episodes if e["fall_s"] is not None]
    impacts = [e for e in falls if e["impact_s"] is not None]
    values: dict[str, Any] = {
        "fell": metrics.fall_time is not None or truth.fallen,
        "fall_time_s": _rounded(metrics.fall_time),
        "max_tilt_deg": round(metrics.max_tilt, 3),
        "distance_m": round(float(np.linalg.norm(
            np.array(truth.torso_position[:2]) - metrics.start_xy)), 4),
        "displacement_m": [round(float(v), 4) for v in
                           np.array(truth.torso_position[:2]) - metrics.start_xy],
        "min_height_m": round(metrics.min_height, 4),
        "heading_change_deg": round(heading, 3),
        "turned_deg": round(metrics.turned, 3),
        "gyro_rms": round(math.sqrt(metrics.gyro_sq_sum / max(1, metrics.samples)), 3),
        "head_reflex_time_s": _rounded(metrics.reflex_time),
        "reflex_triggers": metrics.reflex_triggers,
        "impact_time_s": _rounded(metrics.impact_time),
        "upright_s": (0.0 if metrics.upright_since is None
                      else round(float(robot.world.data.time) - metrics.upright_since, 3)),
        "max_joint_accel": round(metrics.max_accel(metrics.targets), 1),
        "max_motion_accel": round(metrics.max_accel(metrics.module_targets), 1),
        "falls": falls,
        "reflex_before_impact": (None if not impacts else all(
            e["reflex_s"] is not None and e["reflex_s"] <= e["impact_s"] for e in impacts)),
        "min_reflex_lead_s": (None if not impacts or any(e["reflex_s"] is None for e in impacts)
                              else round(min(e["impact_s"] - e["reflex_s"] for e in impacts), 4)),
        "overruns": link.status().overruns,
        "status_queries_per_cycle": round(replies / max(1, cycles), 2),
        "realtime_factor": round(duration / wall, 2) if wall > 0 else None,
    }
    checks = [_check(name, want, values[name]) for name, want in scenario.expect.items()]
    return ScenarioResult(scenario, seed, duration, values, checks,
                          np.array(states) if record_states else None)


def _apply(action: Action, robot: SimRobot, link: DirectLink,
           symbols: FirmwareSymbols) -> None:
    v = action.value
    if action.kind == "push":
        robot.push(float(v["force_n"]), float(v.get("direction_deg", 0.0)),
                   float(v.get("duration_s", 0.1)), float(v.get("elevation_deg", 0.0)),
                   float(v.get("rise_s", 0.0)))
    elif action.kind == "reset":
        if v:
            robot.reset_standing()
    elif action.kind == "lay":
        robot.lay(v)
    elif action.kind == "param":
        try:
            link.param_set(str(v["name"]), v["value"])
        except (KeyError, ValueError) as exc:
            raise ScenarioError(f"action at {action.at_s} s: {exc}") from exc
    elif action.kind == "torque":
        set_torque(link, symbols, bool(v))
    else:
        _apply_motion(action, link)


def _apply_motion(action: Action, link: DirectLink) -> None:
    v = action.value
    try:
        if action.kind == "walk":
            link.request(MotionCommand.WALK, encode_walk(
                float(v.get("vx", 0.0)), float(v.get("vy", 0.0)), float(v.get("vyaw", 0.0))))
        elif action.kind == "stop":
            link.request(MotionCommand.STOP)
        elif action.kind == "special":
            link.request(MotionCommand.SPECIAL_ACTION, encode_special_action(str(v)))
    except (RemoteError, ValueError) as exc:
        raise ScenarioError(f"{action.kind} at {action.at_s} s refused: {exc}") from exc


def set_torque(link: DirectLink, symbols: FirmwareSymbols, on: bool) -> None:
    """Flip ``fw_flags.torque_on`` by a masked write, as the workbench would."""
    field_ = symbols.bitfield("torque_on", "estop")
    width = symbols.size("fw_flags")
    link.masked_write(symbols.address("fw_flags"), field_.value(int(on), width),
                      field_.mask(width))


def _rounded(t: float | None) -> float | None:
    return None if t is None else round(t, 4)


def _check(name: str, want: Any, got: Any) -> dict[str, Any]:
    if isinstance(want, dict):
        ok = got is not None and all(
            (key == "max" and got <= bound) or (key == "min" and got >= bound)
            for key, bound in want.items())
    else:
        ok = got == want
    return {"metric": name, "expected": want, "value": got, "ok": bool(ok)}
