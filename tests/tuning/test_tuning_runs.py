"""The tuning dock's runs as text, without a widget: the channel a run is about, the runs
table's cells, the legend, a push run back from a child process's JSON, and the auto-tuner's
lines."""

from __future__ import annotations

import math

import numpy as np

from workbench.tuning import runs
from workbench.tuning.experiments import TILT, PushSpec, Run, StepSpec
from workbench.tuning.metrics import Response


def _run(spec, channels, **summary) -> Run:
    t = np.arange(0.0, 2.0, 0.01)
    run = Run(spec.label, spec, {"balance.ankle_pitch.kp": 0.4, "balance.ankle_roll.kp": 0.3},
              t, {name: np.zeros_like(t) for name in channels}, 0.5)
    run.summary.update(summary)
    return run


def test_the_channel_a_run_is_about() -> None:
    push = _run(PushSpec(10.0), ["x", TILT])
    assert runs.primary_channel(push) == TILT
    step = _run(StepSpec("balance.output_limit", 0.1), ["x", "balance.output_limit"])
    assert runs.primary_channel(step) == "balance.output_limit"
    assert runs.primary_channel(_run(StepSpec("v", 0.1), ["x", "y"])) == "x"
    assert runs.primary_channel(_run(StepSpec("v", 0.1), [])) == ""
    assert runs.new_channels({"x"}, push) == [TILT]


def test_table_cells_and_legend_name_the_gain_set_or_the_gains() -> None:
    run = _run(PushSpec(10.0), [TILT], fell=False, peak_tilt_deg=4.567, recovery_time_s=None)
    run.metrics[TILT] = Response(0.0, 4.567, 0.2, 12.34, 0.8, 0.05, 0.1)
    cells = runs.table_row(0, run, TILT)
    assert len(cells) == len(runs.RUN_COLUMNS)
    assert cells[0] == f"1: {run.label}"
    assert cells[1] == "ankle_pitch.kp=0.4, ankle_roll.kp=0.3"
    assert cells[2:] == ("no", "–", TILT, "4.57", "12.3", "0.8", "0.05")
    assert runs.RUN_COLUMNS.count("peak") == 1 and not any(
        "peak" in column and column != "peak" for column in runs.RUN_COLUMNS)  # one peak
    other = runs.table_row(1, run, "elsewhere")  # not measured on that channel
    assert other[4:] == ("–",) * 5
    run.summary["gain_set"] = "soft"
    assert runs.legend_name(2, run) == f"3: {run.label} [soft]"
    del run.summary["fell"]
    assert runs.table_row(0, run, TILT)[2] == "–"


def test_a_push_is_named_by_its_impulse_in_newton_seconds() -> None:
    assert PushSpec(10.0).label == "push 1 N·s (10 N over 0.1 s) at 0°, standing"
    walking = PushSpec(6.0, 90.0, duration_s=0.25, walking=True)
    assert walking.label == "push 1.5 N·s (6 N over 0.25 s) at 90°, walking"
    assert "×" not in walking.label


def test_a_push_run_from_a_child_process_json() -> None:
    t = list(np.arange(0.0, 3.0, 0.01))
    tilt = [0.0 if x < 1.0 else 5.0 * math.exp(-(x - 1.0) * 3) for x in t]
    tilt[10] = None  # a sample the child could not take
    data = {"label": "push 10 N", "spec": {"kind": "PushSpec", **PushSpec(10.0).__dict__},
            "gains": {"balance.ankle_pitch.kp": 0.4}, "t": t, "channels": {TILT: tilt},
            "event_s": 1.0, "fell": False, "fall_time_s": None}
    run = runs.run_from_json(data)
    assert isinstance(run.spec, PushSpec) and run.spec.force_n == 10.0
    assert math.isnan(run.channels[TILT][10]) and run.event_s == 1.0 and not run.fell
    assert TILT in run.metrics and abs(run.metrics[TILT].peak - 5.0) < 0.1


def test_auto_tuner_lines() -> None:
    assert runs.progress_text({"evaluations": 3, "budget": 30, "best_cost": 1.23456}) == \
        "3/30: best cost 1.235"
    assert runs.tuned_text({"default_cost": 2.0, "tuned_cost": 1.5,
                            "default_holdout_cost": None, "tuned_holdout_cost": 1.25}) == \
        "cost 2.00 → 1.50; held-out – → 1.25"
    assert runs.num(None) == "–" and runs.num(0.000123456) == "0.000123"
