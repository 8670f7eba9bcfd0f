"""Experiments and the auto-tuner on the simulated robot, headless (needs the native build)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_bridge.native import SIM_LIBRARY
from workbench.tuning import autotune, cost, simrun
from workbench.tuning.experiments import PushSpec, StepSpec
from workbench.tuning.search import tunable_gains
from workbench.tuning.terms import term_paths


@pytest.fixture
def library(native_file) -> Path:
    return native_file(SIM_LIBRARY)


def test_push_run_metrics_match_a_direct_computation(library: Path) -> None:
    from workbench.introspect.program import Program
    terms = term_paths(Program.load(library), "balance.ankle_pitch")
    assert set(terms) == {"p", "i", "d", "output"}
    # A gain of its own: the tuned default of ankle pitch is 0 (tests/sim, kicks).
    run = simrun.run(PushSpec(8.0, 0.0, 0.1, 0.5, 1.5), {"balance.ankle_pitch.kp": 0.08},
                     record=list(terms.values()), library_path=library)
    t, tilt = run.t, run.channels["truth.tilt_deg"]
    after = t >= run.event_s
    baseline = tilt[~after].mean()
    dev = tilt[after] - baseline
    m = run.metrics["truth.tilt_deg"]
    assert m.peak == pytest.approx(dev[np.argmax(np.abs(dev))])
    window = after & (t <= run.event_s + 1.5)
    assert m.rms == pytest.approx(np.sqrt(np.mean((tilt[window] - baseline) ** 2)))
    outside = np.flatnonzero(np.abs(dev) > 2.0)
    assert m.settling_time_s == pytest.approx(t[after][outside[-1] + 1] - run.event_s)
    assert not run.fell and run.summary["recovery_time_s"] == m.settling_time_s
    # The controller reacted: its P term moved after the push, and output = p + i + d.
    p = run.channels[terms["p"]]
    assert np.abs(p[after]).max() > 10 * np.abs(p[~after]).max() + 1e-6
    total = p + run.channels[terms["i"]] + run.channels[terms["d"]]
    clipped = np.abs(total) < 0.19
    assert np.allclose(run.channels[terms["output"]][clipped], total[clipped], atol=1e-6)


def test_step_on_a_parameter_is_recorded_as_applied(library: Path) -> None:
    run = simrun.run(StepSpec("balance.output_limit", -0.05, 0.3, 0.2, 1.0),
                     library_path=library)
    v = run.channels["balance.output_limit"]
    during = (run.t > 0.2) & (run.t <= 0.5)
    assert np.allclose(v[during], v[0] - 0.05, atol=1e-6)
    assert v[-1] == pytest.approx(v[0])  # a pulse comes back
    assert run.metrics["balance.output_limit"].peak == pytest.approx(-0.05, abs=1e-6)


def test_a_strong_push_falls_and_costs_the_fall_penalty(library: Path) -> None:
    evaluation = cost.evaluate({}, [PushSpec(40.0, 0.0, 0.2, 0.5, 2.0)], library_path=library)
    assert evaluation.falls == 1 and evaluation.cost > cost.FALL_PENALTY


def test_autotuner_lowers_training_cost_and_reports_holdout(library: Path) -> None:
    _, gains = tunable_gains(["ankle_pitch", "hip_pitch"], library_path=library)
    training = (PushSpec(11.0, 0.0, 0.1, 0.6, 1.8), PushSpec(10.0, 90.0, 0.1, 0.6, 1.8))
    holdout = (PushSpec(10.5, 45.0, 0.1, 0.7, 1.8),)
    seen = []
    result = autotune.tune(gains, budget=8, seed=0, training=training, holdout=holdout,
                           progress=seen.append, library_path=library)
    assert result.evaluations == len(seen) == 8
    assert result.history[0] == result.default_cost  # the start is evaluated first
    assert result.tuned_cost == min(result.history)
    assert result.tuned_cost < result.default_cost
    assert result.default_holdout_cost is not None and result.tuned_holdout_cost is not None
    assert set(result.gains) == {g.name for g in gains}
    for g in gains:
        assert g.minimum <= result.gains[g.name] <= g.maximum
    # What the search reports as its best set costs that much when evaluated again.
    again = cost.evaluate(result.gains, training, seed=0, library_path=library)
    assert again.cost == pytest.approx(result.tuned_cost)


def test_cancel_stops_the_search(library: Path) -> None:
    _, gains = tunable_gains(["ankle_pitch"], library_path=library)
    token = simrun.CancelToken()

    def stop_after_two(p: autotune.Progress) -> None:
        if p.evaluations == 2:
            token.cancel()

    result = autotune.tune(gains, budget=50, training=(PushSpec(5.0, 0, 0.1, 0.3, 0.8),),
                           progress=stop_after_two, cancel=token, library_path=library)
    assert result.cancelled and result.evaluations == 2


def test_cli_json_reports_costs_and_gains(library: Path) -> None:
    env_root = str(Path(__file__).resolve().parents[2])
    proc = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "tune", "--controllers", "ankle_pitch",
         "--budget", "2", "--json"], capture_output=True, text=True, timeout=240,
        env={**__import__("os").environ, "PYTHONPATH": env_root,
             "FIRMWARE_BRIDGE_NATIVE": str(library.parent)})
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("default_cost", "tuned_cost", "default_holdout_cost", "tuned_holdout_cost"):
        assert isinstance(out[key], float)
    assert set(out["gains"]) == {"balance.ankle_pitch.kp", "balance.ankle_pitch.kd"}
    bad = subprocess.run([sys.executable, "-m", "workbench.cli", "tune", "--controllers",
                          "nope", "--budget", "1"], capture_output=True, text=True,
                         timeout=120, env={**__import__("os").environ, "PYTHONPATH": env_root,
                                           "FIRMWARE_BRIDGE_NATIVE": str(library.parent)})
    assert bad.returncode == 1 and "unknown controller 'nope'" in bad.stderr


def test_a_validation_set_chooses_among_the_finalists(library: Path) -> None:
    _, gains = tunable_gains(["ankle_pitch", "hip_pitch"], library_path=library)
    training = (PushSpec(11.0, 0.0, 0.1, 0.6, 1.8),)
    validation = cost.validation_set(1, seed=0)
    assert validation and validation != cost.training_set(1, seed=0)[1:]  # a stream of its own
    result = autotune.tune(gains, budget=9, seed=0, training=training, holdout=None,
                           validation=validation, library_path=library, optimizer="cma")
    # Four evaluations searched, the rest of the budget on at most five finalists.
    assert len(result.history) == 4 and result.evaluations <= 9
    assert result.validation_pushes == 1
    assert result.default_validation_cost is not None
    assert result.tuned_validation_cost is not None
    # Never worse than the start, on either set; and each figure is what the set costs.
    assert result.tuned_cost <= result.default_cost
    assert result.tuned_validation_cost <= result.default_validation_cost
    assert cost.evaluate(result.gains, validation, seed=0, library_path=library).cost == \
        pytest.approx(result.tuned_validation_cost)
    assert cost.evaluate(result.gains, training, seed=0, library_path=library).cost == \
        pytest.approx(result.tuned_cost)
    with pytest.raises(ValueError, match="budget must exceed 5"):
        autotune.tune(gains, budget=5, training=training, validation=validation,
                      library_path=library)
