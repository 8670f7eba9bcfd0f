"""Benchmark of the auto-tuner: evaluations per minute on 1 and 2 workers, and tuned vs default.

First the throughput, side by side in one run (unless ``--batch 0``): the same batch of
``--batch`` cost evaluations (gain sets spread around the defaults of the searched gains,
over the documented training pushes, ``workbench.tuning.cost.TRAINING``: six pushes of 2.5 s
each per evaluation) on a local process pool of 1 worker and of 2 workers, each pool started
and warmed up (one evaluation per worker) before the clock starts, in ``--rounds`` rounds in
ABBA order (1, 2, 2, 1, ...) so that a load that drifts evens out; the costs of the two must
be equal. With ``--landscape``, the held-out cost (``cost.HOLDOUT``) around the defaults: along
each searched gain (the others at their defaults) in steps of two search units, and on a grid
over the first two gains, as ratios to the defaults' (``F``: a fall). Then, unless ``--budget
0``, a search per seed in ``--seeds`` with ``--optimizer`` on a pool of ``--workers`` (2),
over the documented training pushes and ``--disturbances`` drawn ones (seeded by the seed),
reporting the held-out cost of the start (firmware default) gains against the tuned ones and
their ratio. The machine's load average is printed beside the figures, as they depend on it.
With ``--validation N``, each search keeps its last evaluations back for choosing among its
finalists on N drawn validation pushes (``workbench/tuning/validation.py``). All the seeds'
searches run in this one invocation, one after the other on the same pool, and each seed's
held-out ratio is printed at the end.
Usage: ``FIRMWARE_BRIDGE_NATIVE=... PYTHONPATH=. python bench/tuning.py [--batch N] [--rounds
N] [--budget N] [--seeds 0 1] [--optimizer cma|nelder-mead] [--controllers a,b] [--terms
kp,kd,ki] [--gains balance.lean.gain] [--disturbances N] [--validation N] [--workers N]
[--landscape]``. Prints one JSON object; each search's figures and the landscape also on stderr
as they come.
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
from workbench.tuning.search import search_units, tunable_gains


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


LANDSCAPE_STEPS = (-3, -2, -1, 1, 2, 3)  # of two search units (search.search_units) each
GRID_STEPS = (-2, -1, 0, 1, 2)


def landscape(gains: list, workers: int) -> dict:
    """The held-out cost around the defaults: a slice along each gain (the others at their
    defaults) and a grid over the first two, every point one evaluation on ``cost.HOLDOUT``."""
    x0 = np.array([g.default for g in gains])
    step = 2.0 * search_units(gains, x0)
    defaults = {g.name: g.default for g in gains}
    points: list[tuple[str, dict[str, float]]] = [("default", dict(defaults))]
    for i, g in enumerate(gains):
        for k in LANDSCAPE_STEPS:
            points.append((f"slice {g.name}", {**defaults, g.name: g.clamp(x0[i] + k * step[i])}))
    a, b = gains[0], gains[1]
    for i in GRID_STEPS:
        for j in GRID_STEPS:
            points.append(("grid", {**defaults, a.name: a.clamp(x0[0] + i * step[0]),
                                    b.name: b.clamp(x0[1] + j * step[1])}))
    with open_executor(workers) as pool:
        futures = [pool.submit(evaluate_task, p, cost.HOLDOUT, 0, None) for _, p in points]
        results = [f.result() for f in futures]
    base = results[0].cost
    slices: dict[str, list] = {}
    grid: list[list[float]] = [[0.0] * len(GRID_STEPS) for _ in GRID_STEPS]
    n = 1
    for g in gains:
        row = []
        for _k in LANDSCAPE_STEPS:
            (_, p), r = points[n], results[n]
            row.append({"value": round(p[g.name], 5), "holdout_cost": round(r.cost, 3),
                        "ratio": round(r.cost / base, 3), "falls": r.falls})
            n += 1
        slices[g.name] = row
    for i in range(len(GRID_STEPS)):
        for j in range(len(GRID_STEPS)):
            grid[i][j] = round(results[n].cost / base, 3)
            n += 1
    best = min(range(len(results)), key=lambda k: results[k].cost)
    return {"default_holdout_cost": round(base, 3), "slices": slices,
            "grid": {"rows": a.name, "columns": b.name,
                     "row_values": [round(float(x0[0] + i * step[0]), 5) for i in GRID_STEPS],
                     "column_values": [round(float(x0[1] + j * step[1]), 5) for j in GRID_STEPS],
                     "ratio_to_default": grid},
            "best_point": {"gains": {k: round(v, 5) for k, v in points[best][1].items()},
                           "holdout_cost": round(results[best].cost, 3),
                           "ratio": round(results[best].cost / base, 3)}}


def print_landscape(land: dict) -> None:
    """The landscape as text on stderr (the JSON on stdout has it too)."""
    print(f"held-out cost at the defaults: {land['default_holdout_cost']}", file=sys.stderr)
    for name, row in land["slices"].items():
        cells = "  ".join(f"{c['value']:+.4g}:{c['ratio']:.2f}{'F' * c['falls']}" for c in row)
        print(f"  {name:28s} {cells}", file=sys.stderr)
    g = land["grid"]
    print(f"  grid, rows {g['rows']} {g['row_values']}, columns {g['columns']} "
          f"{g['column_values']}:", file=sys.stderr)
    for row in g["ratio_to_default"]:
        print("    " + "  ".join(f"{v:5.2f}" for v in row), file=sys.stderr)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=8, help="0: no throughput figures")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--budget", type=int, default=12)
    parser.add_argument("--seeds", nargs="+", default=["0"],
                        help="one search per seed, all in this run: 0 1 (or 0,1)")
    parser.add_argument("--optimizer", choices=autotune.OPTIMIZERS, default="cma")
    parser.add_argument("--controllers", default="ankle_pitch,hip_pitch")
    parser.add_argument("--terms", default="kp,kd")
    parser.add_argument("--gains", default="", help="further parameters (balance.lean.gain)")
    parser.add_argument("--disturbances", type=int, default=0,
                        help="drawn training pushes beyond the documented six (per seed)")
    parser.add_argument("--validation", type=int, default=0, metavar="N",
                        help="drawn validation pushes the finalists are chosen on (per seed; "
                             "their evaluations count in the budget)")
    parser.add_argument("--workers", type=int, default=2, help="the searches' pool")
    parser.add_argument("--landscape", action="store_true",
                        help="also the held-out cost around the defaults: along each "
                             "searched gain and on a grid of the first two")
    args = parser.parse_args()
    seeds = [int(s) for part in args.seeds for s in part.split(",") if s.strip()]
    wall0 = time.perf_counter()
    _, gains = tunable_gains([n for n in args.controllers.split(",") if n],
                             [t for t in args.terms.split(",") if t],
                             extra=[g for g in args.gains.split(",") if g])
    rng = np.random.default_rng(0)
    candidates = [{g.name: g.clamp(g.default + rng.normal(0, 0.02) * (g.maximum - g.minimum))
                   for g in gains} for _ in range(args.batch)]
    load_before = os.getloadavg()[0]
    out: dict = {"gains_searched": [g.name for g in gains], "batch": args.batch,
                 "rounds": args.rounds, "cpu_count": os.cpu_count(), "searches": []}
    if args.batch > 0:
        out.update(throughput(candidates, args.rounds))
        out["load_average_1min"] = [round(load_before, 2), round(os.getloadavg()[0], 2)]
    if args.landscape:
        out["landscape"] = landscape(gains, args.workers)
        out["landscape"]["load_average_1min"] = round(os.getloadavg()[0], 2)
        print_landscape(out["landscape"])
    if args.budget > 0:
        with open_executor(args.workers) as pool:
            for seed in seeds:
                training = cost.training_set(args.disturbances, seed)
                validation = cost.validation_set(args.validation, seed)
                load = os.getloadavg()[0]
                r = autotune.tune(gains, budget=args.budget, seed=seed, executor=pool,
                                  optimizer=args.optimizer, training=training,
                                  validation=validation)
                ratio = (r.tuned_holdout_cost / r.default_holdout_cost
                         if r.default_holdout_cost and r.tuned_holdout_cost is not None
                         else None)
                out["searches"].append({
                    "seed": seed, "optimizer": args.optimizer, "budget": args.budget,
                    "training_pushes": len(training), "validation_pushes": len(validation),
                    "workers": args.workers,
                    "evaluations": r.evaluations, "elapsed_s": round(r.elapsed_s, 1),
                    "evaluations_per_minute": round(r.evaluations_per_minute, 2),
                    "default_cost": round(r.default_cost, 3),
                    "tuned_cost": round(r.tuned_cost, 3),
                    "default_holdout_cost": r.default_holdout_cost,
                    "tuned_holdout_cost": r.tuned_holdout_cost,
                    "holdout_ratio": None if ratio is None else round(ratio, 3),
                    "default_validation_cost": _rounded(r.default_validation_cost),
                    "tuned_validation_cost": _rounded(r.tuned_validation_cost),
                    "validation_chose_another": r.best_training_gains is not None,
                    "gains": {k: round(v, 5) for k, v in r.gains.items()},
                    "load_average_1min": [round(load, 2), round(os.getloadavg()[0], 2)]})
                # Each search as it ends, on stderr: a long run stopped early keeps its figures.
                print(json.dumps(out["searches"][-1]), file=sys.stderr, flush=True)
        for search in out["searches"]:
            print(f"seed {search['seed']}: held-out {search['default_holdout_cost']:.3f} -> "
                  f"{search['tuned_holdout_cost']:.3f}, ratio x{search['holdout_ratio']}",
                  file=sys.stderr)
        out["wall_s"] = round(time.perf_counter() - wall0, 1)
    print(json.dumps(out, indent=2))


def _rounded(value: float | None) -> float | None:
    return None if value is None else round(value, 3)


if __name__ == "__main__":
    main()
