"""The stand-up scenarios: lying on the front or the back, the special action, then the stand.

Each built-in scenario (``standup-front``, ``standup-back``) runs once per session, headless on
the real firmware and the MuJoCo body; a per-cycle watcher records the pelvis height, the torso
tilt and, at the end, the foot contacts from the simulator's ground truth. The issue asks for
"lying -> standing, then ``stand`` for 5 s" with zero overruns. Both scenarios must start
really lying and run without overruns, and both must get the robot up and keep it standing:
the face-down one directly, the face-up one by a backward roll onto the front followed by the
face-down sequence (see the comment at the top of ``firmware/motion/special_action.c``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.simbody import GroundTruth
from workbench import sim as scenario

STANDING_HEIGHT_M = 0.28  # pelvis of the standing pose (tests/sim/test_motion_scenarios.py)
FALLEN_TILT_DEG = 60.0  # the simulator's own fallen threshold (simbody.world)


@dataclass
class Run:
    metrics: dict[str, object]
    times: list[float] = field(default_factory=list)
    heights: list[float] = field(default_factory=list)
    tilts: list[float] = field(default_factory=list)
    final: GroundTruth | None = None

    def during(self, start_s: float, end_s: float) -> list[int]:
        return [i for i, t in enumerate(self.times) if start_s <= t < end_s]


_RUNS: dict[str, Run] = {}


def run_once(name: str, library: Path) -> Run:
    """Built-in scenario ``name`` at seed 0 with the body watched every cycle, once."""
    if name not in _RUNS:
        times: list[float] = []
        heights: list[float] = []
        tilts: list[float] = []
        last: list[SimRobot] = []

        def watch(robot: SimRobot) -> None:
            world = robot.world
            times.append(world.time_s)
            heights.append(float(world.data.xpos[world.model.body("pelvis").id][2]))
            tilts.append(world.tilt_deg)
            last[:] = [robot]

        result = scenario.run(scenario.load(name), library_path=library, on_cycle=watch)
        final = last[0].ground_truth() if last else None
        _RUNS[name] = Run(result.metrics, times, heights, tilts, final)
    return _RUNS[name]


def _action_at(name: str, kind: str) -> float:
    return next(a.at_s for a in scenario.BUILTIN[name].actions if a.kind == kind)


@pytest.mark.parametrize("name", ["standup-front", "standup-back"])
def test_standup_scenarios_start_lying_with_no_overruns(sim_library: Path, name: str) -> None:
    r = run_once(name, sim_library)
    laid, action = _action_at(name, "lay"), _action_at(name, "special")
    settled = r.during(laid + 0.5, action)
    assert settled  # the watcher saw the settling phase
    # Really lying when the action starts: past the simulator's fallen tilt, the pelvis low.
    assert min(r.tilts[i] for i in settled) > FALLEN_TILT_DEG
    assert max(r.heights[i] for i in settled) < 0.1  # a lying pelvis, standing is 0.28 m
    assert r.metrics["overruns"] == 0


@pytest.mark.parametrize("name", ["standup-front", "standup-back"])
def test_standup_gets_up_and_stands_five_seconds(sim_library: Path, name: str) -> None:
    r = run_once(name, sim_library)
    # The issue: standing (the stand module) for 5 s after getting up.
    assert r.metrics["upright_s"] >= 5.0
    stood = _action_at(name, "stop")
    assert r.times[-1] - stood >= 5.0  # the stand module really ran for the last 5 s
    end = r.times[-1]
    last5 = r.during(end - 5.0, end + 1.0)
    # On its feet at standing height all through those 5 s: within 3 cm of the 0.28 m of
    # the standing pose (the crouch goes below 0.25 m), the torso within 15 degrees.
    assert min(r.heights[i] for i in last5) > STANDING_HEIGHT_M - 0.03
    assert max(r.tilts[i] for i in last5) < 15.0
    assert r.final is not None and r.final.left_foot_contact and r.final.right_foot_contact
    assert r.metrics["overruns"] == 0
