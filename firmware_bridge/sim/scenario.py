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

Other actions: ``torque = false``, ``reset = true``, ``lay = "front"``. ``metrics = [...]``
names the metrics a text report shows (all by default; JSON always has all).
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

from ..native import SIM_LIBRARY, native_path
from .direct import DirectLink
from .library import SimLibrary
from .robot import SimRobot
from .symbols import FirmwareSymbols

CYCLE_US = 10_000
ACTION_KINDS = ("push", "param", "torque", "reset", "lay")
METRICS = (
    "fell",
    "fall_time_s",
    "max_tilt_deg",
    "distance_m",
    "heading_change_deg",
    "gyro_rms",
    "head_reflex_time_s",
    "impact_time_s",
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
                "force_n", "direction_deg", "duration_s", "elevation_deg"}:
            raise ScenarioError(f"{where}: push = {{ force_n, direction_deg, duration_s, "
                                "elevation_deg }} (force_n required)")
    elif kind == "param":
        if not isinstance(value, dict) or set(value) != {"name", "value"}:
            raise ScenarioError(f"{where}: param = {{ name = \"...\", value = ... }}")
    elif kind in ("torque", "reset"):
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: {kind} must be true or false")
    elif kind == "lay" and value not in ("front", "back"):
        raise ScenarioError(f"{where}: lay must be \"front\" or \"back\"")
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


class _Metrics:
    """Accumulates ground truth once per cycle."""

    def __init__(self, robot: SimRobot) -> None:
        truth = robot.ground_truth()
        self.start_xy = np.array(truth.torso_position[:2])
        self.start_heading = robot.world.heading_deg
        self.max_tilt = truth.tilt_deg
        self.gyro_sq_sum = 0.0
        self.samples = 0
        self.fall_time: float | None = None
        self.impact_time: float | None = None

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


def run(scenario: Scenario, *, seed: int = 0, seconds: float | None = None,
        record_states: bool = False, library_path: Path | None = None,
        on_cycle: Callable[[SimRobot], None] | None = None) -> ScenarioResult:
    """Run a scenario headless on a fresh simulated robot; ``on_cycle(robot)`` is called after
    every cycle (to watch more than the metrics)."""
    duration = scenario.seconds if seconds is None else seconds
    if not duration > 0:
        raise ScenarioError(f"seconds must be positive, not {duration}")
    path = library_path if library_path is not None else native_path(SIM_LIBRARY)
    library = SimLibrary.claim(path)
    try:
        library.init(None)
        robot = SimRobot(library, seed=seed)
        try:
            return _run(scenario, robot, DirectLink(library), path, seed, duration,
                        record_states, on_cycle)
        finally:
            robot.close()
    finally:
        library.release()


def _run(scenario: Scenario, robot: SimRobot, link: DirectLink, elf: Path, seed: int,
         duration: float, record_states: bool,
         on_cycle: Callable[[SimRobot], None] | None) -> ScenarioResult:
    symbols: FirmwareSymbols | None = None
    cycles = round(duration * 1e6 / CYCLE_US)
    pending = [a for a in scenario.actions if a.at_s < duration]
    metrics = _Metrics(robot)
    states = []
    wall0 = time.perf_counter()
    for cycle in range(cycles):
        now_s = cycle * CYCLE_US / 1e6
        while pending and pending[0].at_s <= now_s + 1e-9:
            action = pending.pop(0)
            if action.kind == "torque" and symbols is None:
                symbols = FirmwareSymbols(elf, link.hello)
            _apply(action, robot, link, symbols)
        robot.advance_us(CYCLE_US)
        metrics.sample(robot)
        if record_states:
            states.append(robot.world.state_vector())
        if on_cycle is not None:
            on_cycle(robot)
    wall = time.perf_counter() - wall0
    replies = sum(bus.stats.replies for bus in robot.world.buses)
    truth = robot.ground_truth()
    heading = (robot.world.heading_deg - metrics.start_heading + 180.0) % 360.0 - 180.0
    values: dict[str, Any] = {
        "fell": metrics.fall_time is not None or truth.fallen,
        "fall_time_s": _rounded(metrics.fall_time),
        "max_tilt_deg": round(metrics.max_tilt, 3),
        "distance_m": round(float(np.linalg.norm(
            np.array(truth.torso_position[:2]) - metrics.start_xy)), 4),
        "heading_change_deg": round(heading, 3),
        "gyro_rms": round(math.sqrt(metrics.gyro_sq_sum / max(1, metrics.samples)), 3),
        "head_reflex_time_s": None,  # no head reflex in the firmware yet
        "impact_time_s": _rounded(metrics.impact_time),
        "overruns": link.status().overruns,
        "status_queries_per_cycle": round(replies / max(1, cycles), 2),
        "realtime_factor": round(duration / wall, 2) if wall > 0 else None,
    }
    checks = [_check(name, want, values[name]) for name, want in scenario.expect.items()]
    return ScenarioResult(scenario, seed, duration, values, checks,
                          np.array(states) if record_states else None)


def _apply(action: Action, robot: SimRobot, link: DirectLink,
           symbols: FirmwareSymbols | None) -> None:
    v = action.value
    if action.kind == "push":
        robot.push(float(v["force_n"]), float(v.get("direction_deg", 0.0)),
                   float(v.get("duration_s", 0.1)), float(v.get("elevation_deg", 0.0)))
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
        assert symbols is not None
        set_torque(link, symbols, bool(v))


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
