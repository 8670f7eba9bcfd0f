"""What a scenario is, and how one is read from TOML: a duration, timed actions, expectations.

A :class:`Scenario` holds the simulated duration, :class:`Action` s at given simulated times
and optional expectations on the metrics (a value, or ``{min, max}`` bounds); ``parse`` checks
a parsed TOML document key by key and says in one line what is wrong (:class:`ScenarioError`),
``read_file`` reads one from disk. The file format and every action and metric are described
in ``docs/scenarios.md``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
PUSH_KEYS = ("force_n", "direction_deg", "duration_s", "elevation_deg", "rise_s")
MAX_SECONDS = 3600.0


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
    # A timeline of like parts this long (the fall matrix's): ``parts.run_parts`` can run
    # each on a fresh robot, on an executor. None: one part.
    part_s: float | None = None


def read_file(path: Path) -> Scenario:
    """The scenario in TOML file ``path`` (named after the file unless it names itself)."""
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
    if not _is_number(seconds) or not 0 < seconds <= MAX_SECONDS:
        raise ScenarioError(f"seconds must be a number in (0, 3600], not {seconds!r}")
    actions = tuple(parse_action(i, a) for i, a in enumerate(document.get("actions", [])))
    expect = document.get("expect", {})
    if not isinstance(expect, dict) or set(expect) - set(METRICS):
        raise ScenarioError(f"expect must map metric names ({', '.join(METRICS)}) to values")
    metrics = document.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or set(metrics) - set(METRICS):
        raise ScenarioError(f"metrics must be a list of: {', '.join(METRICS)}")
    return Scenario(str(document.get("name", default_name)), float(seconds),
                    tuple(sorted(actions, key=lambda a: a.at_s)),
                    str(document.get("description", "")), dict(expect), tuple(metrics))


def parse_action(index: int, table: Any) -> Action:
    """Action number ``index`` (from 0) of a document's ``[[actions]]`` list."""
    where = f"action {index + 1}"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table with 'at' and one action")
    at = table.get("at")
    if not _is_number(at) or at < 0:
        raise ScenarioError(f"{where}: 'at' must be a time in seconds >= 0, not {at!r}")
    kinds = [k for k in table if k != "at"]
    if len(kinds) != 1 or kinds[0] not in ACTION_KINDS:
        raise ScenarioError(f"{where}: needs exactly one of {', '.join(ACTION_KINDS)}")
    kind = kinds[0]
    value = table[kind]
    problem = _CHECKS[kind](value)
    if problem:
        raise ScenarioError(f"{where}: {problem}")
    return Action(float(at), kind, value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _finite_numbers(table: dict[str, Any]) -> bool:
    return all(_is_number(v) and math.isfinite(v) for v in table.values())


# Each check returns what is wrong with an action's value, or "" when nothing is.


def _check_push(value: Any) -> str:
    if not isinstance(value, dict) or "force_n" not in value or set(value) - set(PUSH_KEYS):
        return f"push = {{ {', '.join(PUSH_KEYS)} }} (force_n required)"
    if not _finite_numbers(value):
        return "push values must be numbers"
    if not 0.0 <= value.get("rise_s", 0.0) <= value.get("duration_s", 0.1):
        return "push rise_s must be between 0 and duration_s"
    return ""


def _check_param(value: Any) -> str:
    if not isinstance(value, dict) or set(value) != {"name", "value"}:
        return "param = { name = \"...\", value = ... }"
    return ""


def _check_flag(kind: str) -> Callable[[Any], str]:
    return lambda value: "" if isinstance(value, bool) else f"{kind} must be true or false"


def _check_lay(value: Any) -> str:
    return "" if value in ("front", "back") else "lay must be \"front\" or \"back\""


def _check_walk(value: Any) -> str:
    if (not isinstance(value, dict) or not value or set(value) - {"vx", "vy", "vyaw"}
            or not _finite_numbers(value)):
        return "walk = { vx, vy, vyaw } (m/s, m/s, rad/s numbers)"
    return ""


def _check_stop(value: Any) -> str:
    return "" if value is True else "stop must be true"


def _check_special(value: Any) -> str:
    if isinstance(value, str) and 1 <= len(value) <= 32 and value.isascii():
        return ""
    return "special must be an action name (1-32 ASCII characters)"


_CHECKS: dict[str, Callable[[Any], str]] = {
    "push": _check_push,
    "param": _check_param,
    "torque": _check_flag("torque"),
    "reset": _check_flag("reset"),
    "lay": _check_lay,
    "walk": _check_walk,
    "stop": _check_stop,
    "special": _check_special,
}
