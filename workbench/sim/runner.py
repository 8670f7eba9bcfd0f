"""Runs a scenario headless on a fresh simulated robot, as fast as the CPU allows.

Firmware and body advance together in 10 ms cycles (``platform="sim"``: the firmware library
in-process; ``platform="cortex-m"``: the Cortex-M build under QEMU in virtual-time lockstep,
``firmware_bridge.hil``); each action goes in at its exact
simulated time, through the direct link (protocol requests: parameters, torque, motion
commands) or on the body (pushes, reset, lay), so a seed fixes the whole trajectory. After
every cycle the metrics take the ground truth and the firmware's state (``probe``); at the end
the run's metrics are checked against the scenario's expectations (:class:`ScenarioResult`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from firmware_bridge.errors import RemoteError
from firmware_bridge.humanoid import MotionCommand, encode_special_action, encode_walk
from firmware_bridge.sim.direct import DirectLink
from firmware_bridge.sim.headless import headless_robot
from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.sim.runner import CYCLE_US

from .metrics import RunMetrics, check
from .probe import FirmwareProbe
from .spec import Action, Scenario, ScenarioError

# Actions after which the metrics count a new part of the run (see RunMetrics.new_episode).
EPISODE_ACTIONS = ("reset", "lay", "push")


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


PLATFORMS = ("sim", "cortex-m")


def run(scenario: Scenario, *, seed: int = 0, seconds: float | None = None,
        record_states: bool = False, library_path: Path | None = None,
        on_cycle: Callable[[SimRobot], None] | None = None,
        platform: str = "sim", elf: Path | None = None) -> ScenarioResult:
    """Run a scenario headless on a fresh simulated robot; ``on_cycle(robot)`` is called after
    every cycle (to watch more than the metrics). ``platform="cortex-m"`` runs the Cortex-M
    image (``elf``, default: built) on QEMU driving the body instead of the sim library."""
    duration = scenario.seconds if seconds is None else seconds
    if not duration > 0:
        raise ScenarioError(f"seconds must be positive, not {duration}")
    if platform == "cortex-m":
        from firmware_bridge.hil import hil_robot

        with hil_robot(elf, seed) as (board_robot, board_link):
            probe = FirmwareProbe(board_link, board_robot.elf)
            result = _run(scenario, board_robot, board_link, probe,  # type: ignore[arg-type]
                          seed, duration, record_states, on_cycle)
            result.metrics.update(board_robot.board_figures())
            # The firmware's own cycle time, in board time (soft-float on the M3 at 2^-shift).
            result.metrics["board_max_cycle_ms"] = round(
                board_link.status().max_cycle_ns / 1e6, 3)
            return result
    if platform != "sim":
        raise ScenarioError(f"unknown platform {platform!r}: one of {', '.join(PLATFORMS)}")
    with headless_robot(library_path, seed) as (robot, link):
        probe = FirmwareProbe(link, robot.library.path)
        return _run(scenario, robot, link, probe, seed, duration, record_states, on_cycle)


def _run(scenario: Scenario, robot: SimRobot, link: DirectLink, probe: FirmwareProbe,
         seed: int, duration: float, record_states: bool,
         on_cycle: Callable[[SimRobot], None] | None) -> ScenarioResult:
    cycles = round(duration * 1e6 / CYCLE_US)
    pending = [a for a in scenario.actions if a.at_s < duration]
    metrics = RunMetrics(robot)
    states = []
    wall0 = time.perf_counter()
    for cycle in range(cycles):
        now_s = cycle * CYCLE_US / 1e6
        while pending and pending[0].at_s <= now_s + 1e-9:
            action = pending.pop(0)
            _apply(action, robot, link, probe)
            if action.kind in EPISODE_ACTIONS and cycle > 0:
                metrics.new_episode(now_s)
        robot.advance_us(CYCLE_US)
        metrics.sample(robot)
        # The targets first, while the firmware stands at the cycle boundary: on the board the
        # reflex counter's request runs it on until the reply is out, into the next cycle's
        # computation, where a read saw half-made targets (a 12-degree knee "jump").
        joint_targets, motion_targets = probe.joint_targets(), probe.motion_targets()
        # The firmware's time is the end of this cycle.
        metrics.sample_firmware(probe.reflex_triggers(), joint_targets, motion_targets,
                                (cycle + 1) * CYCLE_US / 1e6)
        if record_states:
            states.append(robot.world.state_vector())
        if on_cycle is not None:
            on_cycle(robot)
    wall = time.perf_counter() - wall0
    values = metrics.values(
        robot, overruns=link.status().overruns,
        status_replies=sum(bus.stats.replies for bus in robot.world.buses), cycles=cycles,
        duration_s=duration, wall_s=wall)
    checks = [check(name, want, values[name]) for name, want in scenario.expect.items()]
    return ScenarioResult(scenario, seed, duration, values, checks,
                          np.array(states) if record_states else None)


def _apply(action: Action, robot: SimRobot, link: DirectLink, probe: FirmwareProbe) -> None:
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
        probe.set_torque(bool(v))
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
