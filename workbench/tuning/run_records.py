"""A live experiment's (or a simulated evaluation's) ``Run`` saved as a workbench recording.

``save_run`` writes one MCAP file with ``workbench.record``'s writer, which opens offline in
the window like any recording: each recorded channel on the run's time base (seconds from the
run's start, taken from the firmware's cycle counter), the push or step as a command at the
moment it was applied (what two runs are aligned at), a fall as an event, and the run's spec,
gains and summary as the ``workbench.run`` metadata beside the target's (``metadata``).
``RunSaver`` saves every run of an auto-tune evaluation (``workbench tune --record DIR``), as
the ``on_run`` of ``cost.evaluate``, in whichever process the evaluation runs.
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict
from pathlib import Path

import numpy as np

from workbench.record import RecordingWriter, Variable
from workbench.record.schema import FORMAT, RECORDING_METADATA

from .experiments import PushSpec, Run

RUN_METADATA = "workbench.run"


def command_of(run: Run) -> str:
    """The command a run's event is recorded as: ``push``, ``step`` or ``pulse``."""
    if isinstance(run.spec, PushSpec):
        return "push"
    return "pulse" if run.spec.is_pulse else "step"


def save_run(run: Run, path: str | Path, *,
             metadata: dict[str, dict[str, str]] | None = None) -> Path:
    """Write ``run`` to ``path`` (``RecordingError`` if it cannot be written)."""
    path = Path(path)
    records = dict(metadata or {})
    records.setdefault(RECORDING_METADATA, {"format": FORMAT})
    records[RECORDING_METADATA] = {**records[RECORDING_METADATA], "mode": "experiment",
                                   "time_base": "s from the run's start"}
    records[RUN_METADATA] = {
        "label": run.label, "kind": type(run.spec).__name__,
        "spec": json.dumps(asdict(run.spec)), "gains": json.dumps(run.gains),
        "summary": json.dumps(run.summary, default=str), "event_s": repr(run.event_s)}
    writer = RecordingWriter(path, metadata=records)
    writer.add_variables([Variable(name, "") for name in run.channels])
    t = np.asarray(run.t, dtype=np.float64)
    writer.event("segment", float(t[0]) if len(t) else 0.0, segment=0, mode="experiment",
                 text=run.label)
    for name, values in run.channels.items():
        writer.samples(name, t, np.asarray(values, dtype=np.float64))
    writer.command(command_of(run), run.event_s, args=asdict(run.spec))
    if run.fell:
        writer.event("fell", run.fall_time_s, segment=0, text="the robot fell")
    writer.close()
    return path


class RunSaver:
    """Saves each run it is handed as ``DIR/PREFIX-K-LABEL.mcap`` (K from 1)."""

    def __init__(self, directory: str | Path, prefix: str) -> None:
        self.directory = Path(directory)
        self.prefix = prefix
        self.saved: list[Path] = []

    def __call__(self, run: Run) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        slug = re.sub(r"[^A-Za-z0-9.+-]+", "_", run.label).strip("_")[:60]
        path = self.directory / f"{self.prefix}-{len(self.saved) + 1:02d}-{slug}.mcap"
        self.saved.append(save_run(run, path))
