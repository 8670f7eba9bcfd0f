"""A child process that runs one tuning job headless and reports in JSON lines on stdout.

The window's simulated robot (``sim://``) holds the process's one simulated-firmware library,
so searches and headless experiments run in a child process with its own copy. The job comes
as one JSON object on stdin: ``{"kind": "tune", "controllers": [...], "terms": [...],
"gains": [...], "budget": N, "seed": N, "start": {...}, "optimizer": "cma", "disturbances": N,
"workers": N, "scheduler": "tcp://HOST:PORT", "record_dir": DIR}`` (all but ``kind`` optional;
the search's evaluations run in this process unless ``workers`` > 1 asks for a local pool or
``scheduler`` names a Dask cluster, ``executors.open_executor``; with ``record_dir`` every
evaluation's runs are saved there as recordings) or ``{"kind": "experiment", "spec": {...},
"gains": {...}, "record": [...], "seed": N}``. Each line out is an object with one of
``progress``, ``result`` or ``error``. A bad job ends in an ``error`` line and exit code 1.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from . import autotune, simrun
from . import cost as costs
from .executors import open_executor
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
        _, gains = tunable_gains(job.get("controllers", []), job.get("terms", DEFAULT_TERMS),
                                 extra=job.get("gains", []))
        training = costs.training_set(int(job.get("disturbances", 0)), seed)
        workers = int(job.get("workers", 1))
        scheduler = job.get("scheduler") or None

        def report(p: autotune.Progress) -> None:
            _emit(progress={"evaluations": p.evaluations, "budget": p.budget, "cost": p.cost,
                            "best_cost": p.best_cost, "best_gains": p.best_gains,
                            "elapsed_s": p.elapsed_s})

        record = job.get("record_dir")  # every evaluation's runs saved there as recordings
        with open_executor(workers, scheduler) as executor:
            result = autotune.tune(gains, budget=int(job.get("budget", 20)), seed=seed,
                                   start=job.get("start"), progress=report, training=training,
                                   optimizer=job.get("optimizer", "nelder-mead"),
                                   executor=None if workers <= 1 and not scheduler
                                   else executor,
                                   record_dir=Path(record) if record else None)
        out = result.as_json()
        out["executor"] = (f"Dask cluster at {scheduler}" if scheduler
                           else f"{workers} local processes" if workers > 1 else "in-process")
        return out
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
