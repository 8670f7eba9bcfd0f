"""Experiments and their runs: what was done (a push, a step, a pulse), what was recorded, metrics.

A ``PushSpec`` pushes the simulated robot's torso (direction 0° is forward, 90° its left) with
a force for a duration at a time, while standing or walking; a ``StepSpec`` adds an amplitude
to a parameter or variable at a time and, for a pulse, takes it back after a duration. A
``Run`` is one execution: the gains it ran with, one time base and the recorded channels
(ground truth, gyro rates, each controller's P, I, D and output, joint targets), the event
time, whether the robot fell, and the metrics ``compute_metrics`` derives from exactly those
arrays (``workbench.tuning.metrics``). Runs are exported as CSV (one column per
channel) or JSON (metrics). Execution lives in ``simrun`` (headless) and ``live`` (any target).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from .metrics import Response, response

TILT = "truth.tilt_deg"
RECOVERY_BAND_DEG = 2.0  # tilt within this of its pre-push value counts as recovered
RMS_WINDOW_S = 1.5


@dataclass(frozen=True)
class PushSpec:
    force_n: float
    direction_deg: float = 0.0
    duration_s: float = 0.1
    at_s: float = 1.0
    seconds: float = 3.0
    walking: bool = False
    walk_vx: float = 0.1  # m/s while walking

    def __post_init__(self) -> None:
        _check_times(self.at_s, self.seconds)
        if not (math.isfinite(self.force_n) and 0.0 <= self.force_n <= 500.0):
            raise ValueError(f"push force must be in 0..500 N, not {self.force_n}")
        if not (math.isfinite(self.duration_s) and 0.0 < self.duration_s <= 2.0):
            raise ValueError(f"push duration must be in (0, 2] s, not {self.duration_s}")
        if not math.isfinite(self.direction_deg):
            raise ValueError("push direction must be a finite angle")

    @property
    def label(self) -> str:
        mode = "walking" if self.walking else "standing"
        # The impulse in N·s first, the unit the command bar and the tuning dock push in.
        return (f"push {self.force_n * self.duration_s:.3g} N·s ({self.force_n:g} N over "
                f"{self.duration_s:g} s) at {self.direction_deg:g}°, {mode}")


@dataclass(frozen=True)
class StepSpec:
    variable: str  # parameter name, or a C path on a target with an ELF
    amplitude: float
    duration_s: float | None = None  # None: a step (kept); else a pulse of this length
    at_s: float = 0.5
    seconds: float = 2.0

    def __post_init__(self) -> None:
        _check_times(self.at_s, self.seconds)
        if not math.isfinite(self.amplitude):
            raise ValueError("step amplitude must be a finite number")
        if self.duration_s is not None and not (0.0 < self.duration_s < self.seconds - self.at_s):
            raise ValueError("a pulse must end before the run does")
        if not self.variable.strip():
            raise ValueError("a step needs a variable")

    @property
    def is_pulse(self) -> bool:
        return self.duration_s is not None

    @property
    def label(self) -> str:
        kind = f"pulse {self.duration_s:g} s" if self.is_pulse else "step"
        return f"{kind} {self.amplitude:+g} on {self.variable}"


Spec = PushSpec | StepSpec


def _check_times(at_s: float, seconds: float) -> None:
    if not (math.isfinite(seconds) and 0.0 < seconds <= 60.0):
        raise ValueError(f"a run lasts 0..60 s, not {seconds}")
    if not (math.isfinite(at_s) and 0.0 <= at_s < seconds):
        raise ValueError(f"the event time must be inside the run (0..{seconds} s), not {at_s}")


@dataclass
class Run:
    label: str
    spec: Spec
    gains: dict[str, float]
    t: np.ndarray  # s, from the start of the run
    channels: dict[str, np.ndarray]
    event_s: float  # when the push or step was applied, on the same time base
    fell: bool = False
    fall_time_s: float | None = None
    metrics: dict[str, Response] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        return {"label": self.label, "spec": {"kind": type(self.spec).__name__,
                                              **asdict(self.spec)},
                "gains": self.gains, "event_s": self.event_s, "summary": self.summary,
                "metrics": {k: m.as_json() for k, m in self.metrics.items()}}


def observed_step(spec: Spec, channel: str) -> float:
    """The step a channel should follow: the amplitude on the stepped variable itself."""
    if isinstance(spec, StepSpec) and not spec.is_pulse and channel == spec.variable:
        return spec.amplitude
    return 0.0


def compute_metrics(run: Run) -> None:
    """Fill ``run.metrics`` (per channel) and ``run.summary`` from the recorded arrays."""
    run.metrics = {}
    for name, values in run.channels.items():
        finite = np.isfinite(values)
        if finite.sum() < 2 or not (run.t[finite] >= run.event_s).any():
            continue
        run.metrics[name] = response(run.t[finite], values[finite], run.event_s,
                                     step=observed_step(run.spec, name),
                                     band=RECOVERY_BAND_DEG if name == TILT else None,
                                     window_s=RMS_WINDOW_S)
    summary: dict[str, Any] = {"fell": run.fell, "fall_time_s": run.fall_time_s}
    tilt = run.metrics.get(TILT)
    if tilt is not None:
        summary["peak_tilt_deg"] = round(tilt.baseline + tilt.peak, 4)
        summary["recovery_time_s"] = None if run.fell else tilt.settling_time_s
        summary["tilt_rms_deg"] = round(tilt.rms, 4)
    run.summary = summary


def write_csv(runs: Sequence[Run], out: TextIO | str | Path) -> None:
    """One row per sample per run: run, t, then every channel any run has (blank if absent)."""
    names = sorted({n for r in runs for n in r.channels})
    if isinstance(out, str | Path):
        with open(out, "w", newline="", encoding="utf-8") as f:
            write_csv(runs, f)
        return
    writer = csv.writer(out)
    writer.writerow(["run", "t_s", *names])
    for r in runs:
        for k, t in enumerate(r.t):
            writer.writerow([r.label, f"{t:.6f}",
                             *(f"{r.channels[n][k]:.6g}" if n in r.channels else ""
                               for n in names)])


def write_json(runs: Sequence[Run], path: str | Path) -> None:
    Path(path).write_text(json.dumps([r.as_json() for r in runs], indent=2) + "\n",
                          encoding="utf-8")


def metrics_table(runs: Sequence[Run], channel: str = TILT) -> list[dict[str, Any]]:
    """A row per run for the runs table: summary plus the chosen channel's metrics."""
    rows = []
    for r in runs:
        m = r.metrics.get(channel)
        row: dict[str, Any] = {"run": r.label, **r.summary}
        if m is not None:
            row.update({"peak": m.peak, "overshoot_pct": m.overshoot_pct,
                        "settling_time_s": m.settling_time_s, "rms": m.rms})
        rows.append(row)
    return rows


def gains_label(gains: Mapping[str, float], limit: int = 3) -> str:
    parts = [f"{n.rsplit('.', 2)[-2]}.{n.rsplit('.', 1)[-1]}={v:.3g}"
             for n, v in list(gains.items())[:limit]]
    return ", ".join(parts) + (" …" if len(gains) > limit else "")
