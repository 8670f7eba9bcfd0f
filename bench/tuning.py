"""Benchmark of the auto-tuner: evaluations per minute and held-out cost, tuned vs default.

Runs ``autotune.tune`` on the simulated robot headless over the documented training pushes
(``workbench.tuning.cost.TRAINING``, six pushes of 2.5 s each per evaluation) with a small
budget, then reports the evaluations per minute of wall clock and the held-out cost
(``cost.HOLDOUT``) of the start (firmware default) gains against the tuned ones. Usage:
``FIRMWARE_BRIDGE_NATIVE=... PYTHONPATH=. python bench/tuning.py [--budget N] [--seed N]
[--controllers a,b]``. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json

from workbench.tuning import autotune
from workbench.tuning.search import tunable_gains


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controllers", default="ankle_pitch,hip_pitch")
    args = parser.parse_args()
    _, gains = tunable_gains([n for n in args.controllers.split(",") if n])
    result = autotune.tune(gains, budget=args.budget, seed=args.seed)
    print(json.dumps({
        "budget": args.budget, "seed": args.seed, "gains_searched": len(gains),
        "evaluations": result.evaluations, "elapsed_s": round(result.elapsed_s, 2),
        "evaluations_per_minute": round(result.evaluations_per_minute, 2),
        "default_cost": round(result.default_cost, 3), "tuned_cost": round(result.tuned_cost, 3),
        "default_holdout_cost": result.default_holdout_cost,
        "tuned_holdout_cost": result.tuned_holdout_cost}, indent=2))


if __name__ == "__main__":
    main()
