"""The motion scenarios of the simulated robot: walking, turning, zigzag, kicks, falls, reflex.

Each test runs a built-in scenario (``workbench sim run <name>``) headless on the real firmware
and the MuJoCo body, and asserts the scenario's threshold, written down here next to the
assert. Every threshold is the issue's where it gives one; the others are stated with their
reason. Runs are shared between the asserts of one scenario (each scenario runs once per
session), and every scenario must end with zero overruns of the firmware's 10 ms cycle.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from workbench import sim as scenario
from workbench.cli import main

Runner = Callable[[str], dict[str, Any]]
_RESULTS: dict[str, dict[str, Any]] = {}


def metrics(name: str, library: Path) -> dict[str, Any]:
    """The metrics of built-in scenario ``name`` (seed 0), run once per test session."""
    if name not in _RESULTS:
        _RESULTS[name] = scenario.run(scenario.load(name), library_path=library).metrics
    return _RESULTS[name]


@pytest.fixture
def run(sim_library: Path) -> Runner:
    return lambda name: metrics(name, sim_library)


def test_walk_forward_covers_two_metres_in_twenty_seconds(run: Runner) -> None:
    m = run("walk-forward")
    assert m["fell"] is False and m["upright_s"] == pytest.approx(20.0)
    dx, dy = m["displacement_m"]
    assert dx >= 2.0  # the issue: at least 2 m in 20 s
    assert abs(dy) < 0.5  # and forward, not drifting off to a side
    assert m["overruns"] == 0


def test_walk_sideways_moves_left_facing_forward(run: Runner) -> None:
    m = run("walk-sideways")
    assert m["fell"] is False
    dx, dy = m["displacement_m"]
    # 0.1 m/s commanded for 19.5 s: at least half of it, 1 m, and mostly sideways.
    assert dy >= 1.0 and abs(dx) < 0.3 * dy
    assert abs(m["heading_change_deg"]) < 30.0
    assert m["overruns"] == 0


def test_turn_half_a_turn_in_place(run: Runner) -> None:
    m = run("turn")
    assert m["fell"] is False
    assert 160.0 <= m["turned_deg"] <= 200.0  # 180 degrees, +-20
    assert m["distance_m"] <= 0.15  # in place: the torso stays within 0.15 m
    assert m["overruns"] == 0


def test_zigzag_changes_direction_without_jerks(run: Runner) -> None:
    m = run("walk-zigzag")
    assert m["fell"] is False
    dx, _ = m["displacement_m"]
    assert dx >= 1.5  # it did walk: 0.12 m/s forward for 19.5 s
    # No jerks: the walk's own joint targets below 500 rad/s^2 (a 0.05 rad step in one 10 ms
    # cycle would be 500); with the balance corrections on top below 3000.
    assert m["max_motion_accel"] < 500.0
    assert m["max_joint_accel"] < 3000.0
    assert m["reflex_triggers"] == 0
    assert m["overruns"] == 0


@pytest.mark.parametrize("name", ["kick-left", "kick-right"])
def test_kicks_keep_the_robot_standing(run: Runner, name: str) -> None:
    m = run(name)
    assert m["fell"] is False and m["upright_s"] == pytest.approx(5.0)
    assert m["max_motion_accel"] > 500.0  # the kick did swing the leg
    assert m["reflex_triggers"] == 0
    assert m["overruns"] == 0


def test_crouch_goes_down_and_stands_again(run: Runner) -> None:
    m = run("crouch")
    assert m["fell"] is False
    assert m["min_height_m"] < 0.25  # the pelvis went down from 0.28 m standing
    assert m["upright_s"] == pytest.approx(5.0)
    assert m["overruns"] == 0


@pytest.mark.parametrize("name", ["push-walking", "push-side-walking"])
def test_balance_survives_a_push_while_walking_that_topples_it_without(
        run: Runner, sim_library: Path, name: str) -> None:
    # push-walking: from the front; push-side-walking: from the side.
    on = run(name)
    builtin = scenario.BUILTIN[name]
    # The same timeline and impulse, with balance switched off before anything happens.
    off_scenario = dataclasses.replace(
        builtin, name=f"{name}-balance-off",
        actions=(scenario.Action(0.0, "param", {"name": "balance.enable", "value": 0}),
                 *builtin.actions))
    off = scenario.run(off_scenario, library_path=sim_library).metrics
    push_at = next(a.at_s for a in builtin.actions if a.kind == "push")
    assert off["fell"] is True and off["falls"][0]["fall_s"] > push_at  # toppled by the push
    assert on["fell"] is False and on["max_tilt_deg"] < 30.0  # walked on
    assert on["displacement_m"][0] > 0.5
    assert on["overruns"] == 0 and off["overruns"] == 0


def test_balance_leans_into_a_lasting_side_push_that_topples_it_without(
        run: Runner, sim_library: Path) -> None:
    on = run("push-side-standing")
    builtin = scenario.BUILTIN["push-side-standing"]
    off_scenario = dataclasses.replace(
        builtin, name="push-side-standing-balance-off",
        actions=(scenario.Action(0.0, "param", {"name": "balance.enable", "value": 0}),
                 *builtin.actions))
    off = scenario.run(off_scenario, library_path=sim_library).metrics
    push = next(a for a in builtin.actions if a.kind == "push")
    assert push.value["rise_s"] > 0.0  # a push that builds up, not a shove
    assert off["fell"] is True and off["falls"][0]["fall_s"] > push.at_s  # toppled by the push
    # Stood through it and after it, hardly tilted: the lean kept both feet down.
    assert on["fell"] is False and on["max_tilt_deg"] < 8.0
    assert on["upright_s"] == pytest.approx(builtin.seconds)
    assert on["overruns"] == 0 and off["overruns"] == 0


def test_fall_matrix_reflex_fires_before_every_impact(run: Runner) -> None:
    m = run("fall-matrix")
    falls = m["falls"]
    # 4 directions x 3 strengths, each push topples the robot and hits the ground.
    assert len(falls) == 4 * len(scenario.FALL_MATRIX_FORCES_N)
    for fall in falls:
        assert fall["impact_s"] is not None, fall
        # The reflex's own trigger (firmware counter), after this fall's push and no later
        # than the ground truth's first impact of torso, pelvis or head.
        assert fall["reflex_s"] is not None, fall
        assert fall["start_s"] <= fall["reflex_s"] <= fall["impact_s"], fall
    assert m["reflex_before_impact"] is True and m["min_reflex_lead_s"] > 0.0
    assert m["reflex_triggers"] == len(falls)  # once per fall, no extra trigger
    assert m["overruns"] == 0


def test_no_reflex_in_a_minute_of_walking_turning_and_kicking(run: Runner) -> None:
    m = run("reflex-false-alarms")
    assert m["fell"] is False and m["upright_s"] == pytest.approx(60.0)
    assert m["reflex_triggers"] == 0 and m["head_reflex_time_s"] is None
    assert m["distance_m"] > 1.0 and m["max_motion_accel"] > 500.0  # it walked and kicked
    assert m["overruns"] == 0


def test_the_scenarios_are_built_ins_of_the_cli(sim_library: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("walk-forward", "walk-sideways", "turn", "walk-zigzag", "push-walking",
                 "push-side-walking", "push-side-standing", "fall-matrix",
                 "reflex-false-alarms", "kick-left", "kick-right", "crouch"):
        assert name in scenario.BUILTIN
    assert main(["sim", "run", "turn", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["passed"] is True
    assert 160.0 <= report["turned_deg"] <= 200.0


def test_motion_actions_are_checked_when_read() -> None:
    bad = [
        {"at": 0.0, "walk": {"vx": "fast"}},
        {"at": 0.0, "walk": {"sideways": 0.1}},
        {"at": 0.0, "walk": {"vx": float("nan")}},
        {"at": 0.0, "stop": False},
        {"at": 0.0, "special": ""},
        {"at": 0.0, "special": 3},
        {"at": 0.0, "push": {"force_n": "hard"}},
        {"at": 0.0, "push": {"force_n": 5.0, "duration_s": 1.0, "rise_s": 2.0}},
        {"at": 0.0, "push": {"force_n": 5.0, "rise_s": float("inf")}},
    ]
    for action in bad:
        with pytest.raises(scenario.ScenarioError):
            scenario.parse({"actions": [action]})
    ramp = scenario.parse({"actions": [
        {"at": 1.0, "push": {"force_n": 5.0, "duration_s": 3.0, "rise_s": 1.0}}]})
    assert ramp.actions[0].value["rise_s"] == 1.0


def test_an_unknown_special_action_is_a_clear_error(sim_library: Path) -> None:
    doc = {"seconds": 0.5, "actions": [{"at": 0.1, "special": "moonwalk"}]}
    with pytest.raises(scenario.ScenarioError, match=r"special at 0\.1 s refused"):
        scenario.run(scenario.parse(doc), library_path=sim_library)
