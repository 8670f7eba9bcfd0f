"""``workbench experiment URL``: a step, a pulse or a push on a live target, with its metrics.

``workbench experiment URL --var NAME --amplitude A [--duration D] [--at S] [--seconds S]``
adds ``A`` to a parameter or a variable (C path) of the running firmware at ``--at`` seconds
into the recording and, with ``--duration``, takes it back after ``D`` seconds (a pulse); the
original value is restored when the run ends, also on Ctrl-C or an error. ``--push N
[--direction DEG] [--walking]`` pushes the simulated robot behind ``sim://`` instead. The run
is recorded by target-side streaming (``--poll`` forces host polling) with the firmware's
cycle counter as time base: the stepped variable, the gyro rates, every controller's P, I, D
and output, the joint targets, and on ``sim://`` the ground truth; ``--record PATH`` replaces
the default channels. Prints the metrics of the stepped channel and the tilt (``--all``: of
every channel); ``--json`` prints the run's summary and metrics, ``--csv FILE`` the samples,
``--mcap FILE`` saves the run as a recording (``workbench gui FILE`` opens it).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from firmware_bridge.api import LinkTarget
from firmware_bridge.sim.robot import SimRobot
from workbench.acquire.session import Session
from workbench.record import RecordingError
from workbench.record.metadata import recording_metadata
from workbench.tuning import controllers as ctl
from workbench.tuning import live
from workbench.tuning.experiments import TILT, PushSpec, Run, StepSpec, write_csv
from workbench.tuning.run_records import save_run

from .cmd_read import add_target_arguments, open_session
from .common import UserError, print_json


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "experiment", help="a step, pulse or push on a live target, recorded, with metrics")
    add_target_arguments(parser)
    parser.add_argument("--var", metavar="NAME",
                        help="parameter name or C path of the variable to step")
    parser.add_argument("--amplitude", type=float, help="added to the variable's value")
    parser.add_argument("--duration", type=float,
                        help="pulse length in s (default: a step, kept until the run ends)")
    parser.add_argument("--push", type=float, metavar="N", help="push force (sim:// only)")
    parser.add_argument("--direction", type=float, default=0.0,
                        help="push direction, degrees (0 forward, 90 the robot's left)")
    parser.add_argument("--push-duration", type=float, default=0.1, help="push length in s")
    parser.add_argument("--walking", action="store_true", help="push while walking")
    parser.add_argument("--at", type=float, default=0.5, help="event time into the run (s)")
    parser.add_argument("--seconds", type=float, default=2.0, help="recording length (s)")
    parser.add_argument("--record", action="append", metavar="PATH",
                        help="record this C path (repeatable; replaces the default channels)")
    parser.add_argument("--poll", action="store_true", help="host polling instead of streams")
    parser.add_argument("--all", action="store_true", help="print every channel's metrics")
    parser.add_argument("--json", action="store_true", help="print summary and metrics as JSON")
    parser.add_argument("--csv", metavar="FILE", help="write the recorded samples as CSV")
    parser.add_argument("--mcap", metavar="FILE",
                        help="save the run as a recording (opens offline in the window)")
    parser.set_defaults(func=run)


def _spec(args: argparse.Namespace) -> PushSpec | StepSpec:
    if (args.var is None) == (args.push is None):
        raise UserError("give either --var NAME --amplitude A, or --push N")
    try:
        if args.push is not None:
            return PushSpec(args.push, args.direction, args.push_duration, args.at,
                            args.seconds, args.walking)
        if args.amplitude is None:
            raise UserError("--var needs --amplitude")
        return StepSpec(args.var, args.amplitude, args.duration, args.at, args.seconds)
    except ValueError as exc:
        raise UserError(str(exc)) from None


def _open(args: argparse.Namespace) -> tuple[LinkTarget, Session, SimRobot | None]:
    """Target, session and, behind sim://, the simulated body (for pushes and ground truth)."""
    target, session = open_session(args)
    return target, session, target.body


def run(args: argparse.Namespace) -> int:
    spec = _spec(args)
    target, session, robot = _open(args)
    with target:
        found: list[ctl.Controller] = []
        if target.params is not None:
            found = ctl.discover(target.params.list())
        # The target's facts and the parameters as they are before the run changes any.
        metadata = recording_metadata(session, args.url, "experiment") if args.mcap else None
        try:
            result = live.run_live(spec, target, session, record=args.record,
                                   controllers=found, robot=robot,
                                   mode="poll" if args.poll else "auto")
        except live.LiveError as exc:
            raise UserError(f"{exc}; nothing was changed") from None
        except live.Cancelled:
            raise KeyboardInterrupt from None
    if args.csv:
        write_csv([result], args.csv)
    if args.mcap:
        try:
            save_run(result, args.mcap, metadata=metadata)
        except (OSError, RecordingError) as exc:
            raise UserError(f"{args.mcap}: {exc}") from None
    if args.json:
        print_json(result.as_json())
        return 0
    _print(result, args.all, args.record or [])
    return 0


def _print(result: Run, every: bool, recorded: list[str]) -> None:
    s = result.summary
    print(f"{result.label}: {s['samples']} samples by {s['target_mode']} "
          f"({s['timebase']}), {s['lost_samples']} lost, event at {result.event_s:.3f} s")
    if s.get("fell") is not None:
        recovery = s.get("recovery_time_s")
        print(f"fell: {'yes' if s['fell'] else 'no'}, peak tilt {s.get('peak_tilt_deg')} °, "
              f"recovery {'–' if recovery is None else f'{recovery:.3f} s'}")
    wanted = [n for n in result.metrics if every or n in recorded or n == TILT or
              (isinstance(result.spec, StepSpec) and n == result.spec.variable)]
    width = max([7, *(len(n) for n in wanted)])
    print(f"{'channel':<{width}}  {'baseline':>11} {'peak':>11} {'peak s':>7} "
          f"{'overshoot%':>10} {'settle s':>8} {'RMS':>11}")
    for name in wanted:
        m = result.metrics[name]
        settle = "–" if m.settling_time_s is None else f"{m.settling_time_s:.3f}"
        print(f"{name:<{width}}  {m.baseline:11.5g} {m.peak:11.5g} {m.peak_time_s:7.3f} "
              f"{m.overshoot_pct:10.1f} {settle:>8} {m.rms:11.5g}")
    sys.stdout.flush()
