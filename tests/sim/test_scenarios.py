"""Scenario runs: the built-ins, a TOML timeline, determinism, and bad scenario files.

These run the real firmware on the MuJoCo body headless, as ``workbench sim run`` does.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from firmware_bridge.simbody import JOINT_NAMES
from workbench import sim as scenario
from workbench.cli import main

REQUIRED = {"fell", "fall_time_s", "max_tilt_deg", "distance_m", "heading_change_deg",
            "gyro_rms", "head_reflex_time_s", "impact_time_s", "overruns",
            "status_queries_per_cycle", "realtime_factor"}


def test_stand_holds_for_ten_seconds(sim_library, capsys) -> None:
    assert main(["sim", "run", "stand", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= REQUIRED
    assert report["seconds"] == 10.0
    assert report["fell"] is False and report["fall_time_s"] is None
    assert report["impact_time_s"] is None and report["max_tilt_deg"] < 5.0
    assert report["overruns"] == 0
    # Both buses full of status queries at the factory return delay (500 us).
    assert 20 <= report["status_queries_per_cycle"] <= 32


def test_topple_falls_after_the_push(sim_library, capsys) -> None:
    assert main(["sim", "run", "topple", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["fell"] is True
    assert 1.0 < report["fall_time_s"] < 3.0  # the push comes at 1 s
    assert report["impact_time_s"] >= report["fall_time_s"]
    assert report["max_tilt_deg"] > 60.0 and report["distance_m"] > 0.1


TIMELINE = """
name = "timeline"
seconds = 3.0
metrics = ["fell", "max_tilt_deg"]
[[actions]]
at = 0.5
param = { name = "joint.head_pan.offset", value = -60 }
[[actions]]
at = 1.5
torque = false
[expect]
fell = true
"""


def test_a_toml_timeline_acts_at_its_times(sim_library, tmp_path) -> None:
    path = tmp_path / "timeline.toml"
    path.write_text(TIMELINE)
    head = JOINT_NAMES.index("head_pan")
    seen: list[tuple[float, float, float]] = []
    result = scenario.run(scenario.load(str(path)), on_cycle=lambda robot: seen.append(
        (robot.world.time_s, robot.world.joint_angles()[head],
         robot.ground_truth().height_m)))
    assert result.passed and result.metrics["fell"] is True
    before = [a for t, a, _ in seen if t < 0.5]
    after = [a for t, a, _ in seen if 1.0 < t < 1.5]
    assert max(abs(a) for a in before) < 0.01
    # An offset of -60 units turns the real joint by -60 * 0.29 degrees.
    assert np.allclose(after, np.radians(-60 * 300 / 1024), atol=0.01)
    heights_before_torque_off = [h for t, _, h in seen if 1.0 < t < 1.5]
    assert min(heights_before_torque_off) > 0.2  # still standing until torque goes off
    assert result.metrics["fall_time_s"] > 1.5


def test_same_seed_same_trajectory(sim_library) -> None:
    pushed = scenario.Scenario("push", 1.5, (
        scenario.Action(0.3, "push", {"force_n": 15.0, "direction_deg": 45.0,
                                      "duration_s": 0.1}),
        scenario.Action(0.8, "param", {"name": "joint.waist_yaw.offset", "value": 40}),
    ))
    a = scenario.run(pushed, seed=7, record_states=True)
    b = scenario.run(pushed, seed=7, record_states=True)
    assert a.states is not None and b.states is not None
    assert a.states.shape == b.states.shape == (150, a.states.shape[1])
    assert np.array_equal(a.states, b.states)
    # Not trivially equal: the push and the offset really moved the body.
    assert np.abs(a.states[-1] - a.states[0]).max() > 0.1
    assert list(a.metrics) == list(scenario.METRICS)  # every metric the files may name
    same = {k: v for k, v in a.metrics.items() if k != "realtime_factor"}
    assert same == {k: v for k, v in b.metrics.items() if k != "realtime_factor"}


@pytest.mark.parametrize("text, message", [
    ("seconds = -1", "seconds must be"),
    ("[[actions]]\nat = 1.0\nkick = true", "needs exactly one of"),
    ("[[actions]]\nat = 1.0\nlay = 'side'", "lay must be"),
    ("[expect]\nheight = 3", "expect must map"),
    ("seconds = [", "timeline.toml"),
])
def test_bad_scenario_files_are_clear_errors(tmp_path, capsys, text: str, message: str) -> None:
    path = tmp_path / "timeline.toml"
    path.write_text(text)
    assert main(["sim", "run", str(path)]) == 1
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_unknown_parameter_in_a_timeline_is_a_clear_error(sim_library, tmp_path,
                                                           capsys) -> None:
    path = tmp_path / "p.toml"
    path.write_text("seconds = 0.5\n[[actions]]\nat = 0.1\n"
                    "param = { name = 'no.such', value = 1 }\n")
    assert main(["sim", "run", str(path)]) == 1
    assert "no parameter named 'no.such'" in capsys.readouterr().err


def test_unknown_builtin_is_a_clear_error(capsys) -> None:
    assert main(["sim", "run", "dance"]) == 1
    assert "no built-in scenario 'dance'" in capsys.readouterr().err
