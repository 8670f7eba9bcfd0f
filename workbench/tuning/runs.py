"""The tuning dock's runs as text, without a widget: which channel a run is about, the rows of
the runs table, the names in the overlay's legend, a run back from a child process's JSON, and
the auto-tuner's progress (per evaluation, and the best so far) and result lines.

The dock only shows what these return; they are tested on made-up runs
(tests/tuning/test_tuning_runs.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .experiments import TILT, PushSpec, Run, StepSpec, compute_metrics, gains_label

# One peak: the chosen channel's (for the tilt, what the summary calls the peak tilt less the
# tilt before the push); a second "peak tilt" column showed the same peak twice, differently.
RUN_COLUMNS = ("run", "gains", "fell", "recovery s", "channel", "peak", "overshoot %",
               "settling s", "RMS")


def num(value: Any) -> str:
    """A figure in three significant digits, or a dash when there is none."""
    return "–" if value is None else f"{float(value):.3g}"


def primary_channel(run: Run) -> str:
    """The channel a run is about: tilt when there is ground truth, else what was stepped."""
    if TILT in run.channels:
        return TILT
    if isinstance(run.spec, StepSpec) and run.spec.variable in run.channels:
        return run.spec.variable
    return next(iter(run.channels), "")


def gains_of(run: Run) -> str:
    """The gain set a run was made with: its name when it had one, else the first gains."""
    return run.summary.get("gain_set") or gains_label(run.gains)


def legend_name(k: int, run: Run) -> str:
    """The overlay's legend entry of the ``k``-th run (from 0)."""
    return f"{k + 1}: {run.label} [{gains_of(run)}]"


def table_row(k: int, run: Run, channel: str) -> tuple[str, ...]:
    """The runs table's cells of the ``k``-th run (from 0), measured on ``channel``."""
    m = run.metrics.get(channel)
    s = run.summary
    fell = s.get("fell")
    return (f"{k + 1}: {run.label}", gains_of(run),
            "–" if fell is None else "yes" if fell else "no",
            num(s.get("recovery_time_s")),
            channel if m is not None else "–",
            num(m.peak if m else None), num(m.overshoot_pct if m else None),
            num(m.settling_time_s if m else None), num(m.rms if m else None))


def new_channels(known: set[str], run: Run) -> list[str]:
    """The channels of ``run`` the channel box does not offer yet, in the run's order."""
    return [name for name in run.channels if name not in known]


def run_from_json(data: Mapping[str, Any]) -> Run:
    """A push run as a child process sends it (``null`` samples are NaN), its metrics
    computed here."""
    spec_data = {k: v for k, v in data["spec"].items() if k != "kind"}
    channels = {k: np.array([np.nan if v is None else v for v in a], dtype=np.float64)
                for k, a in data["channels"].items()}
    run = Run(data["label"], PushSpec(**spec_data), data["gains"], np.array(data["t"]),
              channels, float(data["event_s"]), bool(data["fell"]), data["fall_time_s"])
    compute_metrics(run)
    return run


def progress_text(payload: Mapping[str, Any]) -> str:
    """The auto-tuner's progress line: evaluations so far and the best cost."""
    return (f"{payload['evaluations']}/{payload['budget']}: best cost "
            f"{payload['best_cost']:.3f}")


def evaluation_text(payload: Mapping[str, Any]) -> str:
    """The auto-tuner's line of one evaluation: which one and its cost."""
    return f"evaluation {payload['evaluations']}: {payload['cost']:.3f}"


def tuned_text(payload: Mapping[str, Any]) -> str:
    """The auto-tuner's result line: cost before → after, on the training and held-out sets."""
    return (f"cost {payload['default_cost']:.2f} → {payload['tuned_cost']:.2f}; held-out "
            f"{num(payload['default_holdout_cost'])} → {num(payload['tuned_holdout_cost'])}")
