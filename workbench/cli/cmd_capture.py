"""``workbench capture URL NAME... --seconds S [--stream | --poll HZ] [-o FILE.csv]``.

Records variables for a while and writes one CSV row per sample time: the target's timestamp
(control-cycle counter × cycle period) and one column per variable. With ``--stream`` (the
default when the firmware can) the firmware samples every ``--divider``-th control cycle and
pushes records; with ``--poll HZ`` the host reads all variables in one read-many per period.
Prints the achieved rate and the samples lost, so a capture that dropped data says so.
"""

from __future__ import annotations

import argparse
import sys
import threading
from typing import Any

from workbench.acquire.acquisition import Acquisition, ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.acquire.channels import NotPlottable
from workbench.introspect.program import IntrospectError
from workbench.plots.analysis import write_csv

from .cmd_read import add_target_arguments, open_session
from .common import UserError


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("capture", help="record variables to CSV with target time")
    add_target_arguments(parser)
    parser.add_argument("names", nargs="+", metavar="NAME",
                        help="C access path of a number (a struct or array adds its leaves)")
    parser.add_argument("--seconds", type=float, required=True, help="how long to record")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--stream", action="store_true", help="firmware-side streaming")
    mode.add_argument("--poll", type=float, metavar="HZ", help="host polling at HZ")
    parser.add_argument("--divider", type=int, default=1,
                        help="stream every N-th control cycle (default 1)")
    parser.add_argument("-o", "--output", help="CSV file (default: standard output)")
    parser.set_defaults(func=run)


def expand(session: Any, names: list[str]) -> list[str]:
    """Names with structs and arrays replaced by their numeric leaves."""
    from workbench.introspect.leaf_values import is_leaf

    paths: list[str] = []
    for name in names:
        node = session.program.resolve(name)
        leaves = [node] if is_leaf(node) else list(session.program.leaves(node))
        paths.extend(n.path for n in leaves if n.path not in paths)
    return paths


def run(args: argparse.Namespace) -> int:
    if args.seconds <= 0:
        raise UserError("--seconds must be positive")
    if args.poll is not None and not 0 < args.poll <= 1000:
        raise UserError("--poll must be in (0, 1000] Hz")
    target, session = open_session(args)
    with target:
        try:
            paths = expand(session, args.names)
        except IntrospectError as exc:
            raise UserError(str(exc)) from None
        store = SampleStore()
        mode = "poll" if args.poll is not None else "stream" if args.stream else "auto"
        acquisition = Acquisition(session, store, history_s=args.seconds + 5, mode=mode,
                                  poll_hz=args.poll or 50.0)
        try:
            acquisition.reconfigure([ChannelSpec(p, args.divider) for p in paths])
        except (IntrospectError, NotPlottable) as exc:
            raise UserError(str(exc)) from None
        try:
            threading.Event().wait(args.seconds)
        finally:
            stats = acquisition.stats()
            acquisition.stop()
        columns = {p: store.view(p) for p in paths}
        rows = write_csv(args.output or sys.stdout, columns)
    rate = f"{stats.achieved_hz:.1f} Hz" if stats.achieved_hz else "n/a"
    expected = f" of {stats.expected_hz:.1f} Hz" if stats.expected_hz else ""
    print(f"capture: {stats.mode}, {len(paths)} variable(s), {rows} rows, rate {rate}{expected}, "
          f"{stats.lost} sample(s) lost", file=sys.stderr)
    return 0
