"""The window's recorder: what the plots and the watch list acquire, and what is done, to MCAP.

``LiveRecorder`` records one file with ``workbench.record``'s writer while the Record button is
on. Samples come from the plots' ``TappedStore`` as the acquisition stores them (stream or
poll, stamped in target time), and go to one channel per variable; a sequence gap in a stream
is a ``samples_lost`` event (``GapWatch``). The watch list's values are recorded as it reads
them (``watch_read``), on channels of their own (divider 0), except for variables the plots
already record; its reads carry no cycle counter, so their target time is an estimate: the
newest plot sample's time, or the last STATUS cycle counter, advanced by the host clock
since (said in the README). Every command the connection runs (writes, parameter sets, motion
commands, pushes, experiments) goes to the commands channel with its result; the protocol
log's firmware lines go to the log channel (in target time from their cycle) and the
workbench's own lines (connected, errors) become ``note`` events; frames are not recorded.
Each connection is a segment (a reconnected firmware's time starts afresh) and a lost link
is a ``link_lost`` event. The file's metadata (firmware, ELF and its hash, URL, period) is
taken at the start and at each connection; the parameter values are read through the
connection and added when they arrive. ``poll`` (a few times a second) moves the log and
the status over and says when the writer failed (a full disk). The Tuning tab's runs join the
recording when they finish (``record_run``): a live run on the recorded target as channels
``runK/<channel>`` at the target time it ran, a headless one (and each auto-tune evaluation,
``tune_dir``) as recordings of their own in a ``.runs`` folder beside the file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import re
import threading
import time
from collections.abc import Callable, Hashable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from firmware_bridge.errors import TargetError
from workbench.introspect.leaf_values import numeric
from workbench.introspect.program import IntrospectError
from workbench.record.metadata import recording_metadata
from workbench.record.schema import FORMAT, PARAMETER_METADATA, RECORDING_METADATA, Variable
from workbench.record.tap import GapWatch, TappedStore
from workbench.record.writer import RecordingError, RecordingWriter, WriterStats
from workbench.tuning.experiments import Run
from workbench.tuning.run_records import command_of, save_run

from .connection import Connection
from .link_worker import LinkInfo, LinkState
from .log_buffer import KIND_EVENT, KIND_FIRMWARE, LogBuffer
from .records import Capability
from .watch import WatchEntry

WATCH_DIVIDER = 0  # a watch-list channel: polled by the list, target time estimated


class _Clock:
    """Target time now, estimated from the newest target time seen and the host clock."""

    def __init__(self) -> None:
        self.seen: tuple[float, float] | None = None  # (target s, monotonic s)

    def saw(self, target_s: float) -> None:
        self.seen = (target_s, time.monotonic())

    def now(self) -> float | None:
        if self.seen is None:
            return None
        return self.seen[0] + (time.monotonic() - self.seen[1])


class LiveRecorder:
    """Records to ``path`` from ``start`` to ``stop``; see the module docstring."""

    def __init__(self, connection: Connection, store: TappedStore, path: str | Path, *,
                 dividers: Callable[[], dict[str, int]] = dict,
                 log: LogBuffer | None = None) -> None:
        self.connection = connection
        self.store = store
        self.path = Path(path)
        self.dividers = dividers
        self.log = log
        self.writer: RecordingWriter | None = None
        self.started = 0.0
        self.segment = -1
        self.samples = 0
        self._lock = threading.Lock()  # the link thread's taps against start and stop
        self._paths: set[str] = set()
        self._divider_of: dict[str, int] = {}
        self._watch_last: dict[str, float] = {}
        self._gaps: GapWatch | None = None
        self._new_segment: LinkInfo | None = None
        self._clock = _Clock()
        self._status_cycle: int | None = None
        self._log_serial = 0
        self._period_s = 0.01
        self.runs = 0  # Tuning runs recorded or saved beside
        self._tunes = 0

    # ----- start and stop (the caller's thread) -----
    def start(self) -> None:
        """Open the file and start recording (``OSError`` if it cannot be created)."""
        self.writer = RecordingWriter(self.path, metadata={RECORDING_METADATA: {
            "format": FORMAT, "started_utc": time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime()),
            "mode": "window"}})
        self._gaps = GapWatch(self.writer, self._divider_of)
        self.started = time.monotonic()
        if self.log is not None:
            entries = self.log.entries()
            self._log_serial = entries[-1].serial + 1 if entries else 0
        info = self.connection.info
        if info is not None and self.connection.state is LinkState.CONNECTED:
            self.link_connected(info)
        self.connection.subscribe(self)
        self.connection.observe_commands(self._command)
        self.store.tap = self._samples

    def stop(self) -> WriterStats:
        """Stop and close the file (its cache is assembled now: seconds for a long one);
        ``RecordingError`` if the recording failed, saying why."""
        self.store.tap = None
        self.connection.unsubscribe(self)
        self.connection.unobserve_commands(self._command)
        with self._lock:
            writer, self.writer = self.writer, None
        if writer is None:
            return WriterStats()
        self._move_log(writer)
        if self.segment >= 0:
            writer.event("segment_end", None, segment=self.segment, lost=self._lost())
        return writer.close()

    def _lost(self) -> int:
        return self._gaps.lost if self._gaps is not None else 0

    # ----- figures (any thread) -----
    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self.started if self.started else 0.0

    @property
    def bytes_written(self) -> int:
        writer = self.writer
        return writer.stats.bytes_written if writer is not None else 0

    @property
    def dropped(self) -> int:
        """Samples that came faster than the writer could take them (said in the file)."""
        writer = self.writer
        return writer.stats.dropped if writer is not None else 0

    @property
    def error(self) -> str | None:
        writer = self.writer
        return writer.error if writer is not None else None

    def poll(self) -> str | None:
        """Move the protocol log over and note the firmware's cycle; returns why the
        recording failed, if it did (a full disk), else None."""
        writer = self.writer
        if writer is None:
            return None
        self._move_log(writer)
        _stats, status = self.connection.stats()
        if status is not None and status.cycle_counter != self._status_cycle:
            self._status_cycle = status.cycle_counter
            if self._clock.seen is None or self._clock.seen[0] < \
                    status.cycle_counter * self._period_s - 0.5:
                self._clock.saw(status.cycle_counter * self._period_s)
        return writer.error

    def _move_log(self, writer: RecordingWriter) -> None:
        if self.log is None:
            return
        for entry in self.log.since(self._log_serial):
            self._log_serial = entry.serial + 1
            if entry.kind == KIND_FIRMWARE:
                at = (entry.cycle * self._period_s if entry.cycle is not None
                      else self._clock.now() or 0.0)
                writer.log(int(entry.level), entry.text, at, entry.cycle,
                           host_ns=int(entry.timestamp * 1e9))
            elif entry.kind == KIND_EVENT:
                writer.event("note", self._clock.now(), segment=max(self.segment, 0),
                             text=entry.text, level=entry.level.name.lower())

    # ----- the connection's events (link thread) -----
    def link_state(self, state: LinkState, message: str) -> None:
        writer = self.writer
        if writer is not None and self.segment >= 0 and state in (
                LinkState.RECONNECTING, LinkState.DISCONNECTED):
            writer.event("link_lost", None, segment=self.segment,
                         text=message or state.name.lower())

    def link_connected(self, info: LinkInfo) -> None:
        with self._lock:
            self._new_segment = info  # said with the connection's first sample
        writer = self.writer
        if writer is None or info.session is None:
            return
        try:
            meta = recording_metadata(info.session, info.url, "window", parameters=False)
        except (OSError, TargetError) as exc:
            writer.event("note", None, text=f"metadata not read: {exc}")
        else:
            writer.metadata(RECORDING_METADATA, meta[RECORDING_METADATA])
            self._period_s = float(meta[RECORDING_METADATA]["cycle_period_s"])
        if info.capabilities & Capability.PARAMETERS:
            self.connection.list_params(self._parameters)

    def _parameters(self, params: Any, error: BaseException | None) -> None:
        writer = self.writer
        if writer is None or error is not None or not params:
            return
        writer.metadata(PARAMETER_METADATA, {
            p.name: json.dumps({"value": p.value, "unit": p.unit, "type": p.type.name.lower()})
            for p in params})

    # ----- samples (link thread) and watch values (GUI thread) -----
    def _begin_segment(self, writer: RecordingWriter, info: LinkInfo, first_s: float) -> None:
        self.segment += 1
        self._paths.clear()
        self._watch_last.clear()
        assert self._gaps is not None
        self._gaps.restart(self.segment)
        mode = self.connection.plot_mode or "watch"
        self._gaps.watch_gaps(self._period_s, streamed=mode == "stream")
        writer.event("segment", first_s, segment=self.segment, mode=mode, url=info.url,
                     text="recording started" if self.segment == 0
                     else "reconnected; recording on")

    def _variable(self, info: LinkInfo | None, path: str, divider: int) -> Variable:
        c_type = ""
        if info is not None and info.session is not None:
            with contextlib.suppress(IntrospectError, ValueError, KeyError):
                c_type = info.session.resolve(path).type.spell()
        return Variable(path, c_type, divider)

    def _ready(self, writer: RecordingWriter, first_s: float) -> bool:
        """Open the connection's segment if it is new; False before any connection."""
        pending, self._new_segment = self._new_segment, None
        if pending is not None:
            self._begin_segment(writer, pending, first_s)
        return self.segment >= 0

    def _samples(self, key: Hashable, t: np.ndarray, v: np.ndarray, host_ns: int) -> None:
        with self._lock:
            writer = self.writer
            if writer is None or not len(t) or not self._ready(writer, float(t[0])):
                return
            path = str(key)
            if path not in self._paths:
                divider = 1
                with contextlib.suppress(RuntimeError, ValueError):
                    divider = self.dividers().get(path, 1)
                self._divider_of[path] = divider
                writer.add_variables([self._variable(self.connection.info, path, divider)])
                self._paths.add(path)
            assert self._gaps is not None
            self._gaps.seen(path, t)
            writer.samples(path, t, v, host_ns)
            self.samples += len(t)
            self._clock.saw(float(t[-1]))

    def watch_read(self, entries: Iterable[WatchEntry]) -> None:
        """The watch list's values just read: recorded at the estimated target time."""
        host_ns = time.time_ns()
        with self._lock:
            writer = self.writer
            now = self._clock.now()
            if writer is None or now is None or not self._ready(writer, now):
                return
            plotted = set(self.store.keys())
            for entry in entries:
                number = numeric(entry.value)
                if number is None or entry.error or entry.path in plotted:
                    continue
                last = self._watch_last.get(entry.path)
                if last is None:
                    writer.add_variables([self._variable(self.connection.info, entry.path,
                                                         WATCH_DIVIDER)])
                at = now if last is None or now > last else last + 1e-6
                self._watch_last[entry.path] = at
                writer.samples(entry.path, np.array([at]), np.array([number]), host_ns)

    # ----- commands (link thread) -----
    def _command(self, name: str, args: dict[str, Any], result: Any,
                 error: BaseException | None) -> None:
        writer = self.writer
        if writer is not None:
            writer.command(name, None, args=args, result=result,
                           error="" if error is None else str(error))

    # ----- the Tuning tab's runs (GUI thread) -----
    @property
    def runs_dir(self) -> Path:
        """Where the runs that did not happen on the recorded target are saved: beside."""
        return self.path.with_name(self.path.stem + ".runs")

    def record_run(self, run: Run) -> str:
        """A finished Tuning run joins the recording; returns what became of it. A run on
        the connected target (its summary holds ``start_s``, the target time it started
        at): each channel as ``runK/<channel>`` on the recording's time base, its push or
        step as a command at the moment it was applied, a fall as an event. A headless run
        (a fresh simulated robot in a child process, on a time base of its own): saved as
        a recording of its own in ``runs_dir`` and noted here as a ``run_saved`` event."""
        self.runs += 1
        k = self.runs
        start = run.summary.get("start_s")
        t = np.asarray(run.t, dtype=np.float64)
        if start is None or not len(t):
            return self._save_beside(run, k)
        estimated = run.summary.get("timebase") == "host clock"
        if estimated:  # not the cycle counter: placed by the recording's own clock
            now = self._clock.now()
            start = (now if now is not None else float(t[-1])) - float(t[-1])
        start = float(start)
        host_ns = time.time_ns()
        with self._lock:
            writer = self.writer
            if writer is None or not self._ready(writer, start + float(t[0])):
                return f"run {k} not recorded: the recording has no connection yet"
            names = {channel: f"run{k}/{channel}" for channel in run.channels}
            info = self.connection.info
            writer.add_variables([dataclasses.replace(self._variable(info, channel, 1),
                                                      path=name)
                                  for channel, name in names.items()])
            for channel, values in run.channels.items():
                writer.samples(names[channel], start + t,
                               np.asarray(values, dtype=np.float64), host_ns)
            writer.command(command_of(run), start + run.event_s,
                           args={"run": k, "label": run.label,
                                 **dataclasses.asdict(run.spec)})
            if run.fell and run.fall_time_s is not None:
                writer.event("fell", start + run.fall_time_s, segment=self.segment,
                             text=f"run {k}: the robot fell")
        return (f"run {k} ({run.label}) recorded as run{k}/…"
                + (" (placed by the host clock: the run had no cycle counter)"
                   if estimated else ""))

    def _save_beside(self, run: Run, k: int) -> str:
        slug = re.sub(r"[^A-Za-z0-9.+-]+", "_", run.label).strip("_")[:60]
        path = self.runs_dir / f"{k:02d}-{slug}.mcap"
        try:
            self.runs_dir.mkdir(parents=True, exist_ok=True)
            save_run(run, path)
        except (OSError, RecordingError) as exc:
            return f"run {k} not saved: {exc}"
        writer = self.writer
        if writer is not None:
            writer.event("run_saved", self._clock.now(), segment=max(self.segment, 0),
                         text=f"run {k} ({run.label}), headless: {path.name}", file=str(path))
        return f"run {k} ({run.label}) ran headless: saved to {path}"

    def tune_dir(self) -> Path:
        """A folder for an auto-tune job's evaluations (each run a recording), beside the
        file, noted in it as an ``autotune`` event."""
        self._tunes += 1
        folder = self.runs_dir / f"autotune-{self._tunes}"
        writer = self.writer
        if writer is not None:
            writer.event("autotune", self._clock.now(), segment=max(self.segment, 0),
                         text=f"auto-tune started: its evaluations saved to {folder.name}",
                         folder=str(folder))
        return folder
