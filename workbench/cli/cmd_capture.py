"""``workbench capture URL NAME... --seconds S [--stream | --poll HZ] [-o FILE.csv|FILE.mcap]``.

Records variables for a while and writes one CSV row per sample time: the target's timestamp
(control-cycle counter × cycle period) and one column per variable; or, to a file ending in
``.mcap``, a recording (``workbench.record``) written as the samples come, so RAM stays
bounded however long it runs: one channel per variable, the firmware's log, and every gap
(lost samples, a lost link, a stall) as an event of its own; a full disk stops it with a
clear message, keeping what was written. With ``--stream`` (the
default when the firmware can) the firmware samples every ``--divider``-th control cycle and
pushes records; with ``--poll HZ`` the host reads all variables in one read-many per period.
Prints the achieved rate and the samples lost, so a capture that dropped data says so. A link
lost during the capture is noticed at once and said; the capture keeps trying to reopen the
URL until its time is up and, when the target comes back, records on; samples that stop while
the link stays up (a firmware that hangs) are said too. A row with every cell empty marks each
gap (after a reconnect, a restarted firmware's time starts afresh), and a capture with a gap
exits with status 1.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from firmware_bridge.errors import TargetError
from workbench.acquire.acquisition import Acquisition, AcquisitionStats, ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.acquire.channels import NotPlottable
from workbench.acquire.recording import STALL_S
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError
from workbench.plots.analysis import write_csv
from workbench.record.metadata import recording_metadata
from workbench.record.schema import Variable
from workbench.record.tap import LogTap, RecordingStore
from workbench.record.writer import RecordingError, RecordingWriter

from .cmd_read import add_target_arguments, open_session
from .common import UserError

RETRY_S = 0.5  # between attempts to reopen a lost link
WATCH_S = 0.05  # how often the link is looked at while recording
RING_S = 10.0  # what the rings keep while an MCAP recording takes every sample to disk


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("capture",
                                   help="record variables to CSV or MCAP with target time")
    add_target_arguments(parser)
    parser.add_argument("names", nargs="+", metavar="NAME",
                        help="C access path of a number (a struct or array adds its leaves)")
    parser.add_argument("--seconds", type=float, required=True, help="how long to record")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--stream", action="store_true", help="firmware-side streaming")
    mode.add_argument("--poll", type=float, metavar="HZ", help="host polling at HZ")
    parser.add_argument("--divider", type=int, default=1,
                        help="stream every N-th control cycle (default 1)")
    parser.add_argument("-o", "--output",
                        help="CSV file, or an MCAP recording if it ends in .mcap "
                             "(default: CSV on standard output)")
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


@dataclass
class _Segment:
    """What one connection recorded: each path's (times, values), its figures, how it ended."""

    columns: dict[str, tuple[np.ndarray, np.ndarray]]
    stats: AcquisitionStats
    lost: str | None  # why the link went, if it did before the end
    stalls: list[float] = field(default_factory=list)  # last sample time before each stall


def run(args: argparse.Namespace) -> int:
    if args.seconds <= 0:
        raise UserError("--seconds must be positive")
    if args.poll is not None and not 0 < args.poll <= 1000:
        raise UserError("--poll must be in (0, 1000] Hz")
    target, session = open_session(args)
    try:
        paths = expand(session, args.names)
    except IntrospectError as exc:
        target.close()
        raise UserError(str(exc)) from None
    recorder = _open_recorder(args, target, session, paths)
    started = time.monotonic()
    end = started + args.seconds
    segments: list[_Segment] = []
    connection: tuple[Any, Session] | None = (target, session)
    try:
        while connection is not None:
            target, session = connection
            with target:
                segment = _record(args, session, paths, end, recorder, len(segments))
            segments.append(segment)
            if segment.lost is None:
                break
            print(f"capture: link lost at {time.monotonic() - started:.2f} s of "
                  f"{args.seconds:g} s ({segment.lost}); reconnecting", file=sys.stderr)
            connection = _reopen(args, end)
            if connection is not None:
                print(f"capture: reconnected at {time.monotonic() - started:.2f} s; "
                      "recording on", file=sys.stderr)
    except UserError:
        if recorder is not None and recorder.stats.samples == 0:
            _close_recorder(recorder)
            recorder.path.unlink(missing_ok=True)  # a refused variable: no empty recording
        raise
    finally:
        failure = _close_recorder(recorder)
    if recorder is None:
        rows = _write(args.output, segments, paths)
        return _report(segments, len(paths), rows)
    status = _report(segments, len(paths), recorder.stats.samples, recorder.path)
    if recorder.stats.dropped:
        print(f"capture: INCOMPLETE: {recorder.stats.dropped} sample(s) came faster than the "
              "recording could take them and were not written", file=sys.stderr)
        status = 1
    if failure is not None:
        print(f"capture: {failure}", file=sys.stderr)
        return 1
    return status


def _open_recorder(args: argparse.Namespace, target: Any, session: Session, paths: list[str]
                   ) -> RecordingWriter | None:
    """The MCAP recording ``-o`` names, its metadata taken now; None for CSV."""
    if not (args.output or "").lower().endswith(".mcap"):
        return None
    mode = "poll" if args.poll is not None else "stream" if args.stream else "auto"
    try:
        recorder = RecordingWriter(args.output,
                                   metadata=recording_metadata(session, args.url, mode))
    except OSError as exc:
        target.close()
        raise UserError(f"{args.output}: {exc.strerror or exc}") from None
    recorder.add_variables([Variable(p, session.program.resolve(p).type.spell(), args.divider)
                            for p in paths])
    return recorder


def _close_recorder(recorder: RecordingWriter | None) -> str | None:
    """Close the recording; why it failed, if it did (a full disk)."""
    if recorder is None:
        return None
    try:
        recorder.close()
    except RecordingError as exc:
        return str(exc)
    return None


def _record(args: argparse.Namespace, session: Session, paths: list[str], end: float,
            recorder: RecordingWriter | None = None, index: int = 0) -> _Segment:
    """Record until ``end`` or until the link is lost, whichever comes first."""
    mode = "poll" if args.poll is not None else "stream" if args.stream else "auto"
    store = SampleStore() if recorder is None else RecordingStore(
        recorder, dict.fromkeys(paths, args.divider), segment=index)
    history = args.seconds + 5 if recorder is None else min(args.seconds + 5, RING_S)
    acquisition = Acquisition(session, store, history_s=history, mode=mode,
                              poll_hz=args.poll or 50.0)
    untap: Any = lambda: None  # noqa: E731
    if recorder is not None and isinstance(store, RecordingStore):
        store.watch_gaps(acquisition.cycle_period_s, streamed=acquisition.mode == "stream")
        untap = _begin_segment(recorder, acquisition, session, index)
    try:
        acquisition.reconfigure([ChannelSpec(p, args.divider) for p in paths])
    except (IntrospectError, NotPlottable) as exc:
        untap()
        acquisition.stop()
        raise UserError(str(exc)) from None
    print(f"capture: recording {len(paths)} variable(s) by {acquisition.mode}", file=sys.stderr)
    try:
        return _watch(acquisition, store, session, end, recorder, index)
    finally:
        untap()


def _begin_segment(recorder: RecordingWriter, acquisition: Acquisition, session: Session,
                   index: int) -> Any:
    """Say in the recording that a connection's samples start here; tap its log."""
    try:
        now: float | None = acquisition.engine.clock.now_s()
    except TargetError:
        now = None
    recorder.event("segment", now, segment=index, mode=acquisition.mode,
                   url=getattr(session.target, "url", ""),
                   text="recording started" if index == 0 else "reconnected; recording on")
    return LogTap(session.target, recorder, acquisition.cycle_period_s).stop


def _watch(acquisition: Acquisition, store: SampleStore, session: Session, end: float,
           recorder: RecordingWriter | None, index: int) -> _Segment:
    """The capture's loop: notices a lost link, a stall and a recording that failed."""
    paths = [c.path for c in acquisition.channels]
    lost: str | None = None
    stalls: list[float] = []
    stalled = False
    rate = acquisition.stats().expected_hz
    stall_s = max(STALL_S, 3.0 / rate) if rate else STALL_S
    try:
        wait = threading.Event()
        while (left := end - time.monotonic()) > 0:
            if acquisition.link_lost:
                lost = _why_lost(session)
                if recorder is not None:
                    recorder.event("link_lost", None, segment=index, text=lost)
                break
            if recorder is not None and recorder.failed:
                break  # a full disk: said once the recording is closed
            idle = acquisition.engine.idle_s()
            if idle > stall_s and not stalled:
                stalled = True
                last = store.last_time()
                stalls.append(float("-inf") if last is None else last)
                print(f"capture: no samples for {idle:.1f} s although the link is up",
                      file=sys.stderr)
                if recorder is not None:
                    recorder.event("stalled", last, segment=index,
                                   text=f"no samples for {idle:.1f} s although the link is up")
            elif idle < stall_s and stalled:
                stalled = False
                print("capture: samples again", file=sys.stderr)
                if recorder is not None:
                    recorder.event("samples_again", None, segment=index, text="samples again")
            wait.wait(min(WATCH_S, left))
    finally:
        stats = acquisition.stats()
        acquisition.stop()
    if recorder is not None:
        gaps = store.lost if isinstance(store, RecordingStore) else 0
        recorder.event("segment_end", None, segment=index, mode=stats.mode,
                       lost=stats.lost, lost_in_gaps=gaps,
                       achieved_hz=stats.achieved_hz, expected_hz=stats.expected_hz,
                       poll_errors=stats.poll_errors)
        return _Segment({}, stats, lost, stalls)
    return _Segment({p: store.view(p) for p in paths}, stats, lost, stalls)


def _why_lost(session: Session) -> str:
    try:  # a request on a dead link raises the error that ended it
        session.target.read_memory(0, 1)
    except TargetError as exc:
        return str(exc)
    return "the link closed"


def _reopen(args: argparse.Namespace, end: float) -> tuple[Any, Session] | None:
    """The same URL and ELF opened again, or None if they did not come back in time."""
    wait = threading.Event()
    while time.monotonic() < end:
        try:
            return open_session(args)
        except (TargetError, OSError):
            wait.wait(min(RETRY_S, max(0.0, end - time.monotonic())))
        except UserError as exc:  # another build came back, say: not this recording's
            print(f"capture: {exc}; not reconnecting", file=sys.stderr)
            return None
    return None


def _write(output: str | None, segments: list[_Segment], paths: list[str]) -> int:
    if output is None:
        return _write_rows(sys.stdout, segments, paths)
    with open(output, "w", newline="", encoding="utf-8") as handle:
        return _write_rows(handle, segments, paths)


def _write_rows(out: TextIO, segments: list[_Segment], paths: list[str]) -> int:
    """Every segment's rows, an empty row after each stall and each lost link, one header."""
    rows = 0
    gap = csv.writer(out)
    first = True
    for segment in segments:
        cuts = [*segment.stalls, float("inf")]
        lower = float("-inf")
        for k, upper in enumerate(cuts):
            part = {}
            for path, (t, v) in segment.columns.items():
                keep = (t > lower) & (t <= upper)
                part[path] = (t[keep], v[keep])
            text = io.StringIO(newline="")
            rows += write_csv(text, part)
            table = text.getvalue()
            out.write(table if first else table.split("\n", 1)[1])
            first = False
            if k < len(cuts) - 1:
                gap.writerow([""] * (1 + len(paths)))
            lower = upper
        if segment.lost is not None:
            gap.writerow([""] * (1 + len(paths)))
    return rows


def _report(segments: list[_Segment], variables: int, rows: int, mcap: Any = None) -> int:
    stats = segments[-1].stats
    rate = f"{stats.achieved_hz:.1f} Hz" if stats.achieved_hz else "n/a"
    expected = f" of {stats.expected_hz:.1f} Hz" if stats.expected_hz else ""
    lost = sum(s.stats.lost for s in segments)
    links = sum(1 for s in segments if s.lost is not None)
    stalls = sum(len(s.stalls) for s in segments)
    count = f"{rows} rows" if mcap is None else f"{rows} samples in {mcap}"
    print(f"capture: {stats.mode}, {variables} variable(s), {count}, rate {rate}{expected}, "
          f"{lost} sample(s) lost", file=sys.stderr)
    if links or stalls:
        what = [f"the link was lost {links} time(s)"] if links else []
        what += [f"samples stopped {stalls} time(s)"] if stalls else []
        mark = "an empty row marks each gap" if mcap is None else \
            "its /workbench/events channel marks each gap"
        print(f"capture: INCOMPLETE: {', '.join(what)}; {mark}", file=sys.stderr)
        return 1
    return 0
