"""The largest lasting side push the standing robot stands through, with and without the lean.

A hand leaning on the standing robot's side (``push-side-standing``): the force builds up over
``--rise`` seconds (default 2) and holds until ``--duration`` (default 4). For each seed and
both sides the benchmark finds by bisection the largest force (N, to 0.1 N) the robot stands
through *and settles from*: not fallen, and in the last second of the 3 s after the push
|roll| < 4 degrees with both feet down. It does so with ``balance.enable = 0``, with balance
on but ``balance.lean.gain = 0`` (the PIDs alone) and with the defaults (PIDs and lean), in
the same invocation, and prints each threshold and its ratio to the one without balance. Each
bisection (a configuration, a seed, a side) is one task for the tuner's executors
(``workbench.tuning.executors.open_executor``): a local pool of ``--workers`` processes
(default one per core; 1 runs them in this process) or the Dask cluster ``--scheduler``
names; a bisection's runs depend on each other, different bisections do not.

Run: ``PYTHONPATH=. .venv/bin/python bench/lean_threshold.py [--seeds 3] [--workers N |
--scheduler tcp://HOST:PORT]``
(``FIRMWARE_BRIDGE_NATIVE`` names the build, as for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from workbench import sim as sc  # noqa: E402
from workbench.tuning.executors import open_executor  # noqa: E402

PUSH_AT_S = 3.0
SETTLE_S = 3.0
CONFIGS = {
    "balance off": (("balance.enable", 0),),
    "PIDs only (lean gain 0)": (("balance.lean.gain", 0.0),),
    "defaults (PIDs + lean)": (),
}


def stands(params: tuple[tuple[str, float], ...], force: float, direction: float, seed: int,
           rise: float, duration: float) -> bool:
    actions = [sc.Action(0.0, "param", {"name": n, "value": v}) for n, v in params]
    actions.append(sc.Action(PUSH_AT_S, "push", {"force_n": force, "direction_deg": direction,
                                                  "duration_s": duration, "rise_s": rise}))
    end = PUSH_AT_S + duration + SETTLE_S
    last_second: list[tuple[float, bool]] = []

    def on_cycle(robot: object) -> None:
        truth = robot.world.ground_truth()  # type: ignore[attr-defined]
        if truth.time_s > end - 1.0:
            last_second.append((abs(truth.roll_deg),
                                truth.left_foot_contact and truth.right_foot_contact))

    result = sc.run(sc.Scenario("lean-threshold", end, tuple(actions)), seed=seed,
                    on_cycle=on_cycle)
    return (not result.metrics["fell"] and bool(last_second)
            and max(r for r, _ in last_second) < 4.0 and last_second[-1][1])


def threshold(params: tuple[tuple[str, float], ...], direction: float, seed: int, rise: float,
              duration: float, low: float = 1.0, high: float = 20.0) -> float:
    if not stands(params, low, direction, seed, rise, duration):
        return 0.0
    while high - low > 0.1:
        middle = (low + high) / 2
        if stands(params, middle, direction, seed, rise, duration):
            low = middle
        else:
            high = middle
    return low


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--rise", type=float, default=2.0)
    parser.add_argument("--duration", type=float, default=4.0)
    parser.add_argument("--workers", type=int, default=None,
                        help="bisections in parallel on a local pool (default: one per core)")
    parser.add_argument("--scheduler", default=None, help="run on this Dask cluster instead")
    args = parser.parse_args()
    started = time.perf_counter()
    worst: dict[str, float] = {}
    print(f"side push rising over {args.rise} s, held to {args.duration} s; threshold in N")
    with open_executor(args.workers, args.scheduler) as executor:
        futures = {name: [executor.submit(threshold, params, direction, seed, args.rise,
                                          args.duration)
                          for seed in range(args.seeds) for direction in (90.0, 270.0)]
                   for name, params in CONFIGS.items()}
        for name in CONFIGS:
            found = [f.result() for f in futures[name]]
            worst[name] = min(found)
            print(f"  {name:26s} min {min(found):5.2f}  median "
                  f"{statistics.median(found):5.2f}  ({' '.join(f'{f:.2f}' for f in found)})",
                  flush=True)
    base = worst["balance off"]
    for name in list(CONFIGS)[1:]:
        ratio = worst[name] / base if base else float("nan")
        print(f"  ratio {name} / balance off (worst case): {ratio:.2f}")
    print(f"  ({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
