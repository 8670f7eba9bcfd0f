"""A child process that runs one tuning job headless and reports in JSON lines on stdout.

The window's simulated robot (``sim://``) holds the process's one simulated-firmware library,
so searches and headless experiments run in a child process with its own copy. The job comes
as one JSON object on stdin: ``{"kind": "tune", "controllers": [...], "terms": [...],
"budget": N, "seed": N, "start": {...}, "record_dir": DIR}`` (``record_dir``, optional:
every evaluation's runs saved there as recordings) or ``{"kind": "experiment", "spec": {...},
"gains": {...}, "record": [...], "seed": N}``. Each line out is an object with one of
``progress``, ``result`` or ``error``. A bad job ends in an ``error`` line and exit code 1.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from . import autotune, simrun
from .experiments import PushSpec, StepSpec
from .search import DEFAULT_TERMS, tunable_gains


def _emit(**item: Any) -> None:
    sys.stdout.write(json.dumps(item) + "\n")
    sys.stdout.flush()


def spec_from_json(data: dict[str, Any]) -> PushSpec | StepSpec:
    fields = {k: v for k, v in data.items() if k != "kind"}
    kind = data.get("kind", "PushSpec")
    if kind == "PushSpec":
        return PushSpec(**fields)
    if kind == "StepSpec":
        return StepSpec(**fields)
    raise ValueError(f"unknown experiment kind {kind!r}")


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    kind = job.get("kind")
    seed = int(job.get("seed", 0))
    if kind == "tune":
        _, gains = tunable_gains(job.get("controllers", []), job.get("terms", DEFAULT_TERMS))

        def report(p: autotune.Progress) -> None:
            _emit(progress={"evaluations": p.evaluations, "budget": p.budget, "cost": p.cost,
                            "best_cost": p.best_cost, "best_gains": p.best_gains})

        record = job.get("record_dir")  # every evaluation's runs saved there as recordings
        result = autotune.tune(gains, budget=int(job.get("budget", 20)), seed=seed,
                               start=job.get("start"), progress=report,
                               record_dir=Path(record) if record else None)
        return result.as_json()
    if kind == "experiment":
        spec = spec_from_json(job["spec"])
        run = simrun.run(spec, job.get("gains", {}), seed=seed, record=job.get("record", []))
        out = run.as_json()
        out["t"] = run.t.tolist()
        out["channels"] = {k: [None if v != v else v for v in a.tolist()]
                           for k, a in run.channels.items()}
        out["fell"] = run.fell
        out["fall_time_s"] = run.fall_time_s
        return out
    raise ValueError(f"unknown job kind {kind!r}")


def main() -> int:
    try:
        job = json.loads(sys.stdin.read())
        if not isinstance(job, dict):
            raise ValueError("the job must be a JSON object")
        _emit(result=run_job(job))
        return 0
    except Exception as exc:  # reported, not raised: the parent shows it as a message
        _emit(error=f"{type(exc).__name__}: {exc}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
