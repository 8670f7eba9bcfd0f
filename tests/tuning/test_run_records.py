"""A simulated push run saved as a recording reads back as the run: channels, the push as a
command at its time, the fall, the spec and gains; two saved runs overlay at their push."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from workbench.record import open_recording
from workbench.record.overlay import find_mark, marks
from workbench.tuning import autotune, cost, simrun
from workbench.tuning.executors import open_executor
from workbench.tuning.experiments import PushSpec
from workbench.tuning.run_records import save_run
from workbench.tuning.search import tunable_gains


def test_a_push_run_saved_reads_back_as_the_run(tmp_path: Path) -> None:
    run = simrun.run(PushSpec(60.0, at_s=0.5, seconds=1.5), record=["attitude_state.pitch"])
    path = save_run(run, tmp_path / "push.mcap", metadata={"workbench.recording": {"url": "x"}})
    rec = open_recording(path)
    assert rec.complete and set(rec.variables) == set(run.channels)
    for name, values in run.channels.items():
        t, v = rec.column(name, 0)
        np.testing.assert_array_equal(v, values)
        np.testing.assert_allclose(t, run.t, rtol=0, atol=1e-9)
    push = find_mark(marks(rec), "push")
    assert push is not None and abs(push.t - run.event_s) < 1e-9
    assert rec.commands[0].fields["args"]["force_n"] == 60.0
    assert ("fell" in [e.kind for e in rec.events]) == run.fell
    meta = rec.metadata["workbench.run"]
    assert json.loads(meta["spec"])["force_n"] == 60.0 and meta["kind"] == "PushSpec"
    assert rec.metadata["workbench.recording"]["url"] == "x"
    assert rec.metadata["workbench.recording"]["mode"] == "experiment"


def test_workbench_experiment_saves_its_run_with_mcap(sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "exp.mcap"
    result = subprocess.run([sys.executable, "-m", "workbench.cli", "experiment", sim_url,
                             "--push", "20", "--seconds", "1.5", "--mcap", str(out)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    rec = open_recording(out)
    assert rec.commands[0].kind == "push" and abs(rec.commands[0].target_s - 0.5) < 0.02
    assert "truth.tilt_deg" in rec.variables and len(rec.column("truth.tilt_deg", 0)[0]) > 100
    assert rec.metadata["workbench.recording"]["url"] == sim_url
    assert "core.log_level" in rec.parameters


def test_an_auto_tune_records_every_run_of_every_evaluation(tmp_path: Path) -> None:
    _, gains = tunable_gains(["ankle_pitch"])
    kwargs = {"budget": 2, "seed": 1, "training": cost.TRAINING[:1],
              "holdout": cost.HOLDOUT[:1], "optimizer": "nelder-mead"}
    here = autotune.tune(gains, record_dir=tmp_path / "here", **kwargs)
    with open_executor(2) as pool:
        there = autotune.tune(gains, executor=pool, record_dir=tmp_path / "pool", **kwargs)
    assert there.history == here.history
    for folder in ("here", "pool"):
        names = sorted(p.name for p in (tmp_path / folder).glob("*.mcap"))
        # Two training evaluations, then the defaults and the tuned gains on the held-out push.
        assert [n.split("-")[0] for n in names] == ["batch002", "batch002", "eval", "eval"]
        assert names[2].startswith("eval-0001-01-") and names[3].startswith("eval-0002-01-")
    rec = open_recording(next((tmp_path / "pool").glob("eval-0001-*.mcap")))
    assert rec.commands[0].kind == "push"
    gains_used = json.loads(rec.metadata["workbench.run"]["gains"])
    assert set(gains_used) >= {g.name for g in gains}
