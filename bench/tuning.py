"""Benchmark of the auto-tuner: evaluations per minute on 1 and 2 workers, and tuned vs default.

First the throughput, side by side in one run: the same batch of ``--batch`` cost evaluations
(gain sets spread around the defaults of the searched gains, over the documented training
pushes, ``workbench.tuning.cost.TRAINING``: six pushes of 2.5 s each per evaluation) on a
local process pool of 1 worker and of 2 workers, each pool started and warmed up (one
evaluation per worker) before the clock starts, in ``--rounds`` rounds in ABBA order (1, 2, 2,
1, ...) so that a load that drifts evens out; the costs of the two must be equal. Then,
unless ``--budget 0``, a search per seed in ``--seeds`` with ``--optimizer`` on the 2-worker
pool, reporting the held-out cost (``cost.HOLDOUT``) of the start (firmware default) gains
against the tuned ones and their ratio. The machine's load average is printed beside the
figures, as they depend on it. Usage: ``FIRMWARE_BRIDGE_NATIVE=... PYTHONPATH=. python
bench/tuning.py [--batch N] [--rounds N] [--budget N] [--seeds 0,1] [--optimizer cma|nelder-mead]
[--controllers a,b] [--terms kp,kd]``. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from workbench.tuning import autotune, cost
from workbench.tuning.executors import evaluate_task, open_executor
from workbench.tuning.search import tunable_gains


def timed_batch(workers: int, candidates: list[dict[str, float]]) -> tuple[float, list[float]]:
    """Seconds for the batch on a started, warmed-up pool of ``workers``, and the costs."""
    with open_executor(workers) as pool:
        warm = [pool.submit(evaluate_task, candidates[0], cost.TRAINING[:1], 0, None)
                for _ in range(workers)]
        for f in warm:
            f.result()
        t0 = time.perf_counter()
        futures = [pool.submit(evaluate_task, c, cost.TRAINING, 0, None) for c in candidates]
        values = [f.result().cost for f in futures]
        return time.perf_counter() - t0, values


def throughput(candidates: list[dict[str, float]], rounds: int) -> dict:
    """1 and 2 workers in ABBA order (1, 2, 2, 1, ...), so a load that drifts evens out."""
    seconds = {1: 0.0, 2: 0.0}
    costs_of: dict[int, list[float]] = {}
    for r in range(rounds):
        for workers in ((1, 2) if r % 2 == 0 else (2, 1)):
            elapsed, values = timed_batch(workers, candidates)
            seconds[workers] += elapsed
            costs_of.setdefault(workers, values)
    per_minute = {w: rounds * len(candidates) * 60.0 / s for w, s in seconds.items()}
    return {"evaluations_per_minute": {"1_worker": round(per_minute[1], 2),
                                      "2_workers": round(per_minute[2], 2)},
            "speedup_2_workers": round(per_minute[2] / per_minute[1], 2),
            "same_costs": costs_of[1] == costs_of[2]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--budget", type=int, default=12)
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--optimizer", choices=autotune.OPTIMIZERS, default="cma")
    parser.add_argument("--controllers", default="ankle_pitch,hip_pitch")
    parser.add_argument("--terms", default="kp,kd")
    args = parser.parse_args()
    _, gains = tunable_gains([n for n in args.controllers.split(",") if n],
                             [t for t in args.terms.split(",") if t])
    rng = np.random.default_rng(0)
    candidates = [{g.name: g.clamp(g.default + rng.normal(0, 0.02) * (g.maximum - g.minimum))
                   for g in gains} for _ in range(args.batch)]
    load_before = os.getloadavg()[0]
    out: dict = {"gains_searched": len(gains), "batch": args.batch, "rounds": args.rounds,
                 **throughput(candidates, args.rounds),
                 "load_average_1min": [round(load_before, 2), round(os.getloadavg()[0], 2)],
                 "cpu_count": os.cpu_count(), "searches": []}
    if args.budget > 0:
        with open_executor(2) as pool:
            for seed in (int(s) for s in args.seeds.split(",") if s):
                r = autotune.tune(gains, budget=args.budget, seed=seed, executor=pool,
                                  optimizer=args.optimizer)
                ratio = (r.tuned_holdout_cost / r.default_holdout_cost
                         if r.default_holdout_cost and r.tuned_holdout_cost is not None
                         else None)
                out["searches"].append({
                    "seed": seed, "optimizer": args.optimizer, "budget": args.budget,
                    "evaluations": r.evaluations, "elapsed_s": round(r.elapsed_s, 1),
                    "evaluations_per_minute": round(r.evaluations_per_minute, 2),
                    "default_cost": round(r.default_cost, 3),
                    "tuned_cost": round(r.tuned_cost, 3),
                    "default_holdout_cost": r.default_holdout_cost,
                    "tuned_holdout_cost": r.tuned_holdout_cost,
                    "holdout_ratio": None if ratio is None else round(ratio, 3),
                    "gains": r.gains, "load_average_1min": round(os.getloadavg()[0], 2)})
                # Each search as it ends, on stderr: a long run stopped early keeps its figures.
                print(json.dumps(out["searches"][-1]), file=sys.stderr, flush=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
