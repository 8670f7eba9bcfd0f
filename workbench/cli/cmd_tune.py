"""``workbench tune``: auto-tune controller gains on the simulated robot, headless.

``workbench tune [--controllers NAMES] [--terms kp,kd] [--gains PARAMS] [--budget EVALS]
[--seed N] [--disturbances N] [--validation N] [--optimizer cma|nelder-mead] [--workers N |
--scheduler tcp://HOST:PORT] [--json]`` searches the gains of the named controllers
(comma-separated, full or short names; all the firmware registers by default) and any other
parameters ``--gains`` names (``balance.lean.gain``) with CMA-ES (Nelder-Mead when one gain is
searched, or when asked) over the training pushes (widened by ``--disturbances N`` pushes
with small body variations drawn from a generator seeded with ``--seed``, none near a
held-out push; with ``--validation N`` the last evaluations of the budget choose among the
search's best sets on N more drawn pushes), its evaluations on a local pool of ``--workers``
processes (default one per core; 1 runs them in this process) or on the Dask cluster whose
scheduler ``--scheduler`` names (the optional ``[cluster]`` extra), and prints the cost of the
defaults and of the tuned gains on the training and on the held-out pushes, then the tuned
gains. ``--json``
prints one object with ``default_cost``, ``tuned_cost``, ``default_holdout_cost``,
``tuned_holdout_cost`` and ``gains``. ``--save NAME`` stores the tuned gains as a gain set;
``--record DIR`` saves every run of every evaluation there as a recording (``workbench gui
FILE`` opens one; two overlay at their push). The cost is documented in docs/tuning.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from firmware_bridge.native import NativeBuildMissing
from firmware_bridge.sim.library import SimLibraryError
from firmware_bridge.sim.robot import SimRobotError
from workbench.tuning import autotune
from workbench.tuning import cost as costs
from workbench.tuning.executors import ClusterUnavailable, open_executor
from workbench.tuning.gainsets import GainSet, GainSetError, GainSetStore
from workbench.tuning.search import DEFAULT_TERMS, tunable_gains

from .common import UserError, print_json


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("tune", help="auto-tune controller gains on the simulated robot")
    parser.add_argument("--controllers", default="",
                        help="comma-separated controllers (default: all registered)")
    parser.add_argument("--terms", default=",".join(DEFAULT_TERMS),
                        help="gains of each controller to search (default kp,kd)")
    parser.add_argument("--gains", default="", metavar="PARAMS",
                        help="comma-separated further parameters to tune (balance.lean.gain)")
    parser.add_argument("--disturbances", type=int, default=0, metavar="N",
                        help="N more training pushes, drawn with body variations (seeded)")
    parser.add_argument("--validation", type=int, default=0, metavar="N",
                        help="choose among the search's finalists on N drawn validation "
                             "pushes (their evaluations count in the budget)")
    parser.add_argument("--budget", type=int, default=40,
                        help="cost evaluations the search may spend (default 40)")
    parser.add_argument("--seed", type=int, default=0,
                        help="sensor-noise, optimiser and drawn-disturbance seed")
    parser.add_argument("--optimizer", choices=autotune.OPTIMIZERS, default=None,
                        help="cma (default for two gains or more) or nelder-mead")
    parser.add_argument("--workers", type=int, default=None,
                        help="evaluations in parallel on a local process pool "
                             "(default: one per core; 1: in this process)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                        help="evaluate on this Dask cluster instead (needs distributed)")
    parser.add_argument("--save", metavar="NAME", help="store the tuned gains as a gain set")
    parser.add_argument("--record", metavar="DIR",
                        help="save every evaluation's runs as recordings (MCAP) in DIR")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.budget < 1 or args.budget > 100_000:
        raise UserError(f"--budget must be in 1..100000, not {args.budget}")
    if args.seed < 0:
        raise UserError(f"--seed must be non-negative, not {args.seed}")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise UserError(f"--workers must be in 1..1024, not {args.workers}")
    if not 0 <= args.disturbances <= 10_000:
        raise UserError(f"--disturbances must be in 0..10000, not {args.disturbances}")
    if not 0 <= args.validation <= 10_000:
        raise UserError(f"--validation must be in 0..10000, not {args.validation}")
    if args.scheduler and args.workers is not None:
        raise UserError("--workers and --scheduler exclude each other")
    names = [n for n in args.controllers.split(",") if n.strip()]
    terms = [t.strip() for t in args.terms.split(",") if t.strip()]
    extra = [g.strip() for g in args.gains.split(",") if g.strip()]
    try:
        _chosen, gains = tunable_gains(names, terms, extra=extra)
        training = costs.training_set(args.disturbances, args.seed)
        validation = costs.validation_set(args.validation, args.seed)

        def show(p: autotune.Progress) -> None:
            if not args.json:
                print(f"\revaluation {p.evaluations}/{p.budget}: cost {p.cost:.3f}, "
                      f"best {p.best_cost:.3f}", end="", file=sys.stderr, flush=True)

        optimizer = args.optimizer or ("cma" if len(gains) >= 2 else "nelder-mead")
        with open_executor(args.workers, args.scheduler) as executor:
            result = autotune.tune(gains, budget=args.budget, seed=args.seed, progress=show,
                                   executor=executor, optimizer=optimizer, training=training,
                                   validation=validation,
                                   record_dir=Path(args.record) if args.record else None)
        if not args.json:
            print(file=sys.stderr)
    except (KeyError, ValueError) as exc:
        raise UserError(str(exc.args[0] if isinstance(exc, KeyError) else exc)) from exc
    except (NativeBuildMissing, SimLibraryError, SimRobotError, ClusterUnavailable,
            OSError) as exc:
        raise UserError(str(exc)) from exc
    if args.save:
        try:
            note = (f"workbench tune, {result.optimizer}, budget {args.budget}, seed {args.seed}, "
                    f"{len(training)} training pushes")
            path = GainSetStore().save(GainSet(args.save, result.gains, note, result.as_json()))
        except GainSetError as exc:
            raise UserError(str(exc)) from exc
        if not args.json:
            print(f"saved gain set {args.save!r} to {path}")
    if args.json:
        print_json(result.as_json())
        return 0
    print(f"{result.optimizer}: {result.evaluations} evaluations of {len(training)} training "
          f"pushes in {result.elapsed_s:.1f} s ({result.evaluations_per_minute:.1f} per minute)")
    print(f"{'':10s} {'training':>10s} {'held-out':>10s}")
    print(f"{'default':10s} {result.default_cost:10.3f} {_num(result.default_holdout_cost)}")
    print(f"{'tuned':10s} {result.tuned_cost:10.3f} {_num(result.tuned_holdout_cost)}")
    print("tuned gains:")
    for name, value in result.gains.items():
        print(f"  {name:32s} {value:+.5f}   (was {result.start_gains[name]:+.5f})")
    return 0


def _num(value: float | None) -> str:
    return f"{'-':>10s}" if value is None else f"{value:10.3f}"
