"""The widened training set: drawn pushes and body variations, seeded, disjoint from held-out.

Drawing needs no simulation; the variations are checked on the simulated body (they must
change what the robot does, the nominal one must change nothing) and through the executors
(the same seed and gains cost the same in-process and on a pool, variations included).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.simbody import World
from firmware_bridge.simbody.variations import BodyVariation, apply
from workbench.tuning import cost, disturbances, simrun
from workbench.tuning.disturbances import Disturbance, draw, near
from workbench.tuning.executors import InlineExecutor, evaluate_task, open_executor
from workbench.tuning.experiments import PushSpec


@pytest.fixture
def library(native_file) -> Path:
    return native_file(SIM_LIBRARY)


def test_draws_repeat_for_a_seed_extend_with_the_count_and_differ_between_seeds() -> None:
    first = draw(40, seed=3)
    assert draw(40, seed=3) == first
    assert draw(60, seed=3)[:40] == first
    other = draw(40, seed=4)
    assert not set(first) & set(other)
    assert len({d.seed for d in first}) == 40  # each push its own sensor noise
    assert len({d.body for d in first}) == 40
    walking = [d for d in first if d.push.walking]
    assert 0 < len(walking) < 40
    for d in first:
        p, b = d.push, d.body
        low, high = disturbances.RANGES["walking_n" if p.walking else "standing_n"]
        assert low <= p.force_n <= high and 0.0 <= p.direction_deg < 360.0
        assert 0.8 <= p.at_s <= 1.2 and p.seconds == 2.5
        assert abs(b.mass_scale - 1) <= 0.05 and abs(b.ground_friction_scale - 1) <= 0.2
        assert abs(b.joint_friction_scale - 1) <= 0.3 and 0.0 <= b.backlash_deg <= 0.4
        assert max(abs(c) for c in b.sensor_bias_counts) <= 3.0 and not b.nominal


def test_the_held_out_set_stays_disjoint_from_the_training_set() -> None:
    # The test can fail: each held-out push is near itself and near a push a hair away.
    for h in cost.HOLDOUT:
        assert near(h, h)
        assert near(PushSpec(h.force_n + 0.5, h.direction_deg + 359.0, h.duration_s,
                             h.at_s + 0.05, h.seconds, h.walking), h)
    for seed in range(5):
        training = cost.training_set(300, seed)
        assert len(training) == len(cost.TRAINING) + 300
        assert training[:len(cost.TRAINING)] == cost.TRAINING
        pushes = [disturbances.push_of(t) for t in training]
        assert not [p for p in pushes for h in cost.HOLDOUT if near(p, h)]
        assert not set(pushes) & set(cost.HOLDOUT)
    # Without the held-out set to avoid, 300 draws do come near it: the rejection is real.
    assert [p for d in draw(300, 0) for h in cost.HOLDOUT if near(p := d.push, h)]


def test_a_variation_changes_the_model_it_is_applied_to() -> None:
    nominal, varied = World(seed=1), World(seed=1)
    variation = BodyVariation(1.04, 0.8, 1.3, 0.3, (1.0, -2.0, 0.5, 3.0, 0.0, -1.0))
    apply(varied, variation)
    assert varied.model.body_mass.sum() == pytest.approx(1.04 * nominal.model.body_mass.sum())
    assert np.allclose(varied.model.body_inertia, 1.04 * nominal.model.body_inertia)
    assert np.allclose(varied.model.geom_friction[:, 0], 0.8 * nominal.model.geom_friction[:, 0])
    assert np.allclose(varied.model.dof_frictionloss, 1.3 * nominal.model.dof_frictionloss)
    assert np.allclose(varied.imu.zero_bias - nominal.imu.zero_bias,
                       variation.sensor_bias_counts)
    # The backlash: a moving setpoint drags the actuator's target half the play behind it.
    varied.set_backlash(0.02)
    for _ in range(3):
        varied._goal += 0.01  # what a goal write does, without a bus
        varied.step()
    assert np.allclose(varied.data.ctrl, varied._setpoint - 0.01)
    with pytest.raises(ValueError):
        BodyVariation(mass_scale=0.0)


def test_each_variation_changes_the_simulated_run_and_the_nominal_one_nothing(
        library: Path) -> None:
    spec = PushSpec(10.0, 30.0, 0.1, 0.4, 1.2)
    plain = simrun.run(spec, seed=1, library_path=library, truth=False)
    tilt = plain.channels["truth.tilt_deg"]
    nominal = simrun.run(spec, seed=1, library_path=library, truth=False, body=BodyVariation())
    assert np.array_equal(nominal.channels["truth.tilt_deg"], tilt)
    for variation in (BodyVariation(mass_scale=1.05), BodyVariation(ground_friction_scale=0.8),
                      BodyVariation(joint_friction_scale=1.3), BodyVariation(backlash_deg=0.3),
                      BodyVariation(sensor_bias_counts=(0.0, 0.0, 0.0, 3.0, 0.0, 0.0))):
        varied = simrun.run(spec, seed=1, library_path=library, truth=False, body=variation)
        again = simrun.run(spec, seed=1, library_path=library, truth=False, body=variation)
        assert not np.array_equal(varied.channels["truth.tilt_deg"], tilt), variation
        assert np.array_equal(again.channels["truth.tilt_deg"], varied.channels["truth.tilt_deg"])


def test_drawn_disturbances_cost_the_same_in_process_and_on_a_pool(library: Path) -> None:
    drawn = tuple(Disturbance(PushSpec(d.push.force_n, d.push.direction_deg, 0.1, 0.4, 1.0,
                                       d.push.walking), d.seed, d.body)
                  for d in draw(3, seed=7))
    gains = ({"balance.ankle_pitch.kp": 0.03}, {"balance.ankle_pitch.kp": 0.08})
    here = [InlineExecutor().submit(evaluate_task, g, drawn, 0, str(library)).result().costs
            for g in gains]
    assert here[0] != here[1]
    # The run seed is the disturbance's own: another evaluation seed changes nothing.
    assert evaluate_task(gains[0], drawn, 5, str(library)).costs == here[0]
    with open_executor(2) as pool:
        assert not isinstance(pool, InlineExecutor)
        futures = [pool.submit(evaluate_task, g, drawn, 0, str(library)) for g in gains]
        assert [f.result().costs for f in futures] == here


def test_cli_tunes_on_the_widened_training_set(library: Path) -> None:
    root = str(Path(__file__).resolve().parents[2])
    proc = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "tune", "--controllers", "ankle_pitch",
         "--terms", "kp", "--budget", "1", "--seed", "4", "--disturbances", "2", "--workers",
         "1", "--json"], capture_output=True, text=True, timeout=400,
        env={**os.environ, "PYTHONPATH": root, "FIRMWARE_BRIDGE_NATIVE": str(library.parent)})
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    training = cost.training_set(2, 4)
    assert out["training_pushes"] == len(training) == len(cost.TRAINING) + 2
    assert out["default_cost"] == cost.evaluate(out["start_gains"], training, seed=4,
                                                library_path=library).cost
