"""Push recovery of the balance control on the simulated robot, at every phase of the gait.

The scenario tests push at one chosen instant; a push's effect depends on where in the step it
lands (which foot carries the weight, how far the sway has gone). This benchmark pushes at
``--phases`` instants spread over two steps (one gait cycle) and counts the falls with the
default balance gains and with ``balance.enable = 0`` on the same timeline, in the same run:

* walking forward at 0.15 m/s, pushed from the front (``--force-front``, default 8.5 N for 0.1 s,
  the ``push-walking`` scenario's impulse);
* walking, pushed from the left and from the right (``--force-side``, default 5 N for 0.1 s);
* standing, pushed from the left (``--force-stand``, default 16 N for 0.1 s: the standing pose
  takes 15 N without balance, topples at 16).

It prints, per case, the falls with and without balance and their ratio (a figure below 1 is a
benefit). Each run is a fresh headless robot, seed 0, faster than real time, submitted to the
tuner's executors (``workbench.tuning.executors.open_executor``): a local pool of
``--workers`` processes (default one per core; 1 runs them in this process) or the Dask
cluster ``--scheduler`` names; the figures do not depend on where the runs ran.

Run: ``PYTHONPATH=. .venv/bin/python bench/push_recovery.py [--phases N] [--workers N |
--scheduler tcp://HOST:PORT]``
(``FIRMWARE_BRIDGE_NATIVE`` names the build, as for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from workbench import sim as sc  # noqa: E402
from workbench.tuning.executors import open_executor  # noqa: E402

GAIT_CYCLE_S = 0.6  # two steps of walk.x.time_per_step (300 ms): the pushes cover one cycle
FIRST_PUSH_S = 3.0  # the walk's gentle start is over
AFTER_PUSH_S = 3.0


def fell(balance: bool, force: float, direction: float, at: float, walking: bool) -> bool:
    actions = [sc.Action(0.0, "param", {"name": "balance.enable", "value": int(balance)})]
    if walking:
        actions.append(sc.Action(0.5, "walk", {"vx": 0.15, "vy": 0.0, "vyaw": 0.0}))
    actions.append(sc.Action(at, "push", {"force_n": force, "direction_deg": direction,
                                          "duration_s": 0.1}))
    result = sc.run(sc.Scenario("push-phase", at + AFTER_PUSH_S, tuple(actions)))
    return bool(result.metrics["fell"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--phases", type=int, default=16)
    parser.add_argument("--force-front", type=float, default=8.5)
    parser.add_argument("--force-side", type=float, default=5.0)
    parser.add_argument("--force-stand", type=float, default=16.0)
    parser.add_argument("--workers", type=int, default=None,
                        help="runs in parallel on a local pool (default: one per core)")
    parser.add_argument("--scheduler", default=None, help="run on this Dask cluster instead")
    args = parser.parse_args()
    cases = (("walking, pushed from the front", args.force_front, 180.0, True),
             ("walking, pushed from the left", args.force_side, 270.0, True),
             ("walking, pushed from the right", args.force_side, 90.0, True),
             ("standing, pushed from the left", args.force_stand, 270.0, False))
    start = time.perf_counter()
    times = [FIRST_PUSH_S + GAIT_CYCLE_S * i / args.phases for i in range(args.phases)]
    with open_executor(args.workers, args.scheduler) as executor:
        # Every run at once: the pool works through them while the lines below wait in order.
        futures = {(case, balance): [executor.submit(fell, balance, force, direction, t,
                                                     walking) for t in times]
                   for case, (_label, force, direction, walking) in enumerate(cases)
                   for balance in (True, False)}
        for case, (label, force, _direction, _walking) in enumerate(cases):
            on = sum(f.result() for f in futures[case, True])
            off = sum(f.result() for f in futures[case, False])
            _print_case(label, force, args.phases, on, off)
    print(f"({time.perf_counter() - start:.0f} s)")
    return 0


def _print_case(label: str, force: float, phases: int, on: int, off: int) -> None:
    ratio = f"{on / off:.2f}" if off else "n/a (no falls without balance)"
    print(f"{label}, {force:g} N x 0.1 s at {phases} phases: falls with balance "
          f"{on}/{phases}, without {off}/{phases}; ratio {ratio}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
