"""``workbench sim``: scripted runs of the simulated robot, headless and as fast as possible.

``workbench sim run SCENARIO [--seed N] [--seconds S] [--json]`` runs a built-in scenario
(``stand``, ``topple``; ``workbench sim list`` shows them) or a TOML scenario file on a fresh
simulated robot (the real firmware on the MuJoCo body) and reports the metrics: fell, fall and
impact time, maximum tilt, distance, heading change, gyro RMS, overruns, status queries per
cycle, real-time factor. ``--platform cortex-m`` runs the same scenario on the Cortex-M build
under QEMU driving the body in virtual-time lockstep (``firmware_bridge.hil``); the JSON then
adds the board's figures (icount shift, stops). ``--workers N`` or ``--scheduler
tcp://HOST:PORT`` runs the scenario's parts (the fall matrix's twelve falls) each on a fresh
robot, on a local pool of N processes (1: in this process) or a Dask cluster, like ``workbench
tune``'s evaluations (``workbench.sim.parts``); the same seed gives the same metrics on any of
them, with the same names and checks as a whole run. The exit code is 0 when every expectation of
the scenario holds and 1 when one fails, so scripts and CI can use it directly.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from firmware_bridge.errors import LinkError
from firmware_bridge.hil.robot import HilError
from firmware_bridge.native import NativeBuildMissing
from firmware_bridge.sim.library import SimLibraryError
from firmware_bridge.sim.robot import SimRobotError
from workbench import sim as scenarios
from workbench.introspect.program import IntrospectError
from workbench.sim.runner import PLATFORMS
from workbench.tuning.executors import ClusterUnavailable, open_executor

from .common import UserError, print_json


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("sim", help="run scenarios on the simulated robot")
    actions = parser.add_subparsers(dest="sim_command", metavar="ACTION", required=True)
    run_parser = actions.add_parser("run", help="run a scenario and report its metrics")
    run_parser.add_argument("scenario", help="built-in name (see `sim list`) or a TOML file")
    run_parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed (default 0)")
    run_parser.add_argument("--seconds", type=float, default=None,
                            help="simulated duration (default: the scenario's)")
    run_parser.add_argument("--json", action="store_true", help="print one JSON object")
    run_parser.add_argument("--platform", choices=PLATFORMS, default="sim",
                            help="sim: the firmware library in-process (default); cortex-m: "
                                 "the Cortex-M build on QEMU driving the body in lockstep")
    run_parser.add_argument("--elf", help="with --platform cortex-m: the image to run "
                                          "(default: build the humanoid's)")
    run_parser.add_argument("--workers", type=int, default=None, metavar="N",
                            help="run the scenario's parts (fall-matrix: each fall) on fresh "
                                 "robots, on a local pool of N processes (1: in this process)")
    run_parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                            help="run the parts on this Dask cluster instead (needs "
                                 "distributed)")
    run_parser.set_defaults(func=run)
    list_parser = actions.add_parser("list", help="list the built-in scenarios")
    list_parser.set_defaults(func=list_builtins)


def list_builtins(args: argparse.Namespace) -> int:
    for name, s in scenarios.BUILTIN.items():
        print(f"{name:10s} {s.seconds:5.1f} s  {s.description}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.seed < 0:
        raise UserError(f"--seed must be non-negative, not {args.seed}")
    if args.seconds is not None and not 0 < args.seconds <= 3600:
        raise UserError(f"--seconds must be in (0, 3600], not {args.seconds}")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise UserError(f"--workers must be in 1..1024, not {args.workers}")
    in_parts = args.workers is not None or bool(args.scheduler)
    if args.scheduler and args.workers is not None:
        raise UserError("--workers and --scheduler exclude each other")
    if in_parts and args.platform != "sim":
        raise UserError("--workers and --scheduler run on the sim platform only")
    try:
        scenario = scenarios.load(args.scenario)
        if in_parts:
            with open_executor(args.workers, args.scheduler) as executor:
                result = scenarios.run_parts(scenario, seed=args.seed, seconds=args.seconds,
                                             executor=executor)
        else:
            result = scenarios.run(scenario, seed=args.seed, seconds=args.seconds,
                                   platform=args.platform,
                                   elf=Path(args.elf) if args.elf else None)
    except (scenarios.ScenarioError, NativeBuildMissing, SimLibraryError, SimRobotError,
            IntrospectError, HilError, LinkError, ClusterUnavailable, OSError) as exc:
        raise UserError(str(exc)) from exc
    if args.json:
        print_json(result.as_json())
    else:
        print(f"scenario {scenario.name}: {result.seconds:g} s simulated, seed {result.seed}")
        for name in scenario.metrics:
            print(f"  {name:26s} {_show(result.metrics[name])}")
        for check in result.checks:
            verdict = "ok" if check["ok"] else "FAILED"
            print(f"  expect {check['metric']} {check['expected']}: {verdict}")
    return 0 if result.passed else 1


def _show(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)
