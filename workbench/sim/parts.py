"""A scenario run as independent parts, each on a fresh robot, on any ``concurrent.futures``
Executor, with the parts' metrics merged into the scenario's own.

A scenario whose timeline is a row of like parts (``Scenario.part_s``: the fall matrix's
twelve 4 s parts of a push, a fall and a reset to standing) can run each part on a fresh
simulated robot instead of one robot through all of them. ``split`` cuts the timeline at
every ``part_s`` (a scenario without ``part_s`` is one part); ``run_part`` is the unit of work
handed to the executor: a module-level function with plain data in (the part, the seed, the
library's path) and out (the part's metrics), so it runs unchanged in this process, on a
spawned process pool or on a Dask worker (``workbench.tuning.executors.open_executor``), and
the same seed gives the same metrics wherever it runs. ``run_parts`` submits every part at
once, reads the results in the timeline's order and merges them (``merge``): times shifted by
the part's start, counts summed, extremes taken, where the robot ended from the last part
(every part starts standing where the first did, as a reset puts it), and the scenario's
expectations checked on the merged metrics as on one run. The metrics are the same names as a
whole run's; their values are those of fresh robots, not of one robot carrying the firmware's
state (attitude filter, reflex) from one part into the next, so they differ a little from
``runner.run``'s.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from .metrics import check, min_reflex_lead, reflex_before_impact
from .runner import ScenarioResult, run
from .spec import Scenario, ScenarioError

# Episode fields that are times since the start of the run.
_EPISODE_TIMES = ("start_s", "fall_s", "impact_s", "reflex_s")
CYCLE_S = 0.01


def split(scenario: Scenario, seconds: float | None = None) -> list[tuple[float, Scenario]]:
    """The parts of ``scenario`` cut to ``seconds`` (default its own), each with its start."""
    duration = scenario.seconds if seconds is None else seconds
    if not duration > 0:
        raise ScenarioError(f"seconds must be positive, not {duration}")
    step = scenario.part_s or duration
    parts = []
    start = 0.0
    index = 0
    while start < duration - 1e-9:
        end = min(start + step, duration)
        actions = tuple(dataclasses.replace(a, at_s=round(a.at_s - start, 9))
                        for a in scenario.actions if start - 1e-9 <= a.at_s < end - 1e-9)
        parts.append((start, Scenario(f"{scenario.name}[{index}]", round(end - start, 9),
                                      actions, scenario.description, {}, scenario.metrics)))
        index += 1
        start = round(step * index, 9)
    return parts


def run_part(part: Scenario, seed: int, library_path: str | None) -> dict[str, Any]:
    """One part's metrics on a fresh robot (the executor's task: plain data both ways)."""
    path = Path(library_path) if library_path is not None else None
    return run(part, seed=seed, library_path=path).metrics


def run_parts(scenario: Scenario, *, seed: int = 0, seconds: float | None = None,
              executor: Executor | None = None, library_path: Path | None = None
              ) -> ScenarioResult:
    """``scenario`` part by part on ``executor`` (none: here, one after the other)."""
    parts = split(scenario, seconds)
    path = None if library_path is None else str(library_path)
    wall0 = time.perf_counter()
    if executor is None:
        results = [run_part(p, seed, path) for _, p in parts]
    else:
        futures = [executor.submit(run_part, p, seed, path) for _, p in parts]
        try:
            results = [f.result() for f in futures]
        finally:
            for f in futures:
                f.cancel()
    wall = time.perf_counter() - wall0
    values = merge([(start, p.seconds, m) for (start, p), m in zip(parts, results, strict=True)],
                   wall)
    checks = [check(name, want, values[name]) for name, want in scenario.expect.items()]
    duration = sum(p.seconds for _, p in parts)
    return ScenarioResult(scenario, seed, round(duration, 9), values, checks)


def merge(parts: Sequence[tuple[float, float, dict[str, Any]]], wall_s: float
          ) -> dict[str, Any]:
    """The scenario's metrics from its parts' ``(start s, seconds, metrics)``, in order."""
    metrics = [m for _, _, m in parts]
    cycles = [round(s / CYCLE_S) for _, s, _ in parts]
    falls = [_shifted(e, start) for start, _, m in parts for e in m["falls"]]
    impacts = [e for e in falls if e["impact_s"] is not None]
    last = metrics[-1]
    duration = sum(s for _, s, _ in parts)
    return {
        "fell": any(m["fell"] for m in metrics),
        "fall_time_s": _first(parts, "fall_time_s"),
        "max_tilt_deg": max(m["max_tilt_deg"] for m in metrics),
        "distance_m": last["distance_m"],
        "displacement_m": list(last["displacement_m"]),
        "min_height_m": min(m["min_height_m"] for m in metrics),
        "heading_change_deg": last["heading_change_deg"],
        "turned_deg": round(sum(m["turned_deg"] for m in metrics), 3),
        "gyro_rms": round(math.sqrt(sum(m["gyro_rms"] ** 2 * n for m, n in zip(
            metrics, cycles, strict=True)) / max(1, sum(cycles))), 3),
        "head_reflex_time_s": _first(parts, "head_reflex_time_s"),
        "reflex_triggers": sum(m["reflex_triggers"] for m in metrics),
        "impact_time_s": _first(parts, "impact_time_s"),
        "upright_s": _upright(parts),
        "max_joint_accel": max(m["max_joint_accel"] for m in metrics),
        "max_motion_accel": max(m["max_motion_accel"] for m in metrics),
        "falls": falls,
        "reflex_before_impact": reflex_before_impact(impacts),
        "min_reflex_lead_s": min_reflex_lead(impacts),
        "overruns": sum(m["overruns"] for m in metrics),
        "status_queries_per_cycle": round(sum(m["status_queries_per_cycle"] * n for m, n in zip(
            metrics, cycles, strict=True)) / max(1, sum(cycles)), 2),
        "realtime_factor": round(duration / wall_s, 2) if wall_s > 0 else None,
    }


def _shifted(episode: dict[str, Any], start: float) -> dict[str, Any]:
    return {k: (None if v is None else round(v + start, 4)) if k in _EPISODE_TIMES else v
            for k, v in episode.items()}


def _first(parts: Sequence[tuple[float, float, dict[str, Any]]], name: str) -> float | None:
    for start, _, m in parts:
        if m[name] is not None:
            return round(m[name] + start, 4)
    return None


def _upright(parts: Sequence[tuple[float, float, dict[str, Any]]]) -> float:
    """Upright until the end, counted back through the parts upright all the way (a fresh
    part starts upright, as a reset to standing does)."""
    total = 0.0
    for _, seconds, m in reversed(parts):
        total += m["upright_s"]
        if m["upright_s"] < seconds - CYCLE_S - 1e-9:
            break
    return round(total, 3)
