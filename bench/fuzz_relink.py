"""The firmware killed and restarted under the window's link: the headless ``Connection``.

A ``Connection`` (the link worker the window runs on, no Qt) is attached to the POSIX firmware
over TCP with its ELF, acquires the cycle counter for the plots by streaming and refreshes a
watch list through one READ_MANY, as the window does. The firmware is killed (SIGKILL) and
started again on the same port, again and again. Each kill is ``clean`` when the connection
goes to reconnecting, comes back connected, and then both the plots (new samples in the store,
after ``configure_plots`` again, as the window asks on each new link) and the watch (a fresh
counter value) resume; ``hang`` when one of them has not happened ``STALL_S`` after the last
step that did (a slow machine is slow, a stuck link is stuck); ``crash`` when a callback gets
an error other than the link's own, a thread dies with an exception or the worker logs an
internal error; ``wrong`` when a reconnect took longer than the bound derived from the run's
own reconnects (``retry_interval`` plus three times their median: a loaded machine moves the
median, an outlier still stands out), or when threads or file descriptors are left over once
it is done. ``reconnect_s`` lists every reconnect time (restart's "listening" line to
connected) for the figures.
"""

from __future__ import annotations

import os
import statistics
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzz_frames import Tally

from firmware_bridge.errors import LinkError
from workbench.acquire.acquisition import ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.model.connection import Connection
from workbench.model.link_worker import LinkInfo, LinkSettings, LinkState
from workbench.model.log_buffer import KIND_EVENT
from workbench.model.watch import WatchList

STALL_S = 10.0  # no step forward (a state, a sample, a watch value) for this long: a hang
RETRY_S = 0.3
COUNTER = "sched_stats.cycle_counter"
SETTLE_SAMPLES = 5  # plot samples to see after a reconnect before the next kill


@dataclass
class RelinkFigures:
    """What the run measured besides the tally."""

    reconnect_s: list[float] = field(default_factory=list)
    noticed_s: list[float] = field(default_factory=list)  # kill to "reconnecting"
    bound_s: float = 0.0
    threads: tuple[int, int] = (0, 0)  # (after the first connect, at the end)
    fds: tuple[int, int] = (0, 0)

    def line(self) -> str:
        if not self.reconnect_s:
            return "relink: no reconnect measured"
        r = sorted(self.reconnect_s)
        return (f"relink: reconnect median {statistics.median(r):.3f} s, max {r[-1]:.3f} s "
                f"(bound {self.bound_s:.3f} s); lost noticed in median "
                f"{statistics.median(self.noticed_s):.3f} s; threads {self.threads[0]} -> "
                f"{self.threads[1]}, fds {self.fds[0]} -> {self.fds[1]}")


class _Events:
    """Connection listener: every state with its time, and the new links' infos."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.states: list[tuple[LinkState, float]] = []
        self.infos: list[LinkInfo] = []

    def link_state(self, state: LinkState, message: str) -> None:
        with self.cond:
            self.states.append((state, time.monotonic()))
            self.cond.notify_all()

    def link_connected(self, info: LinkInfo) -> None:
        with self.cond:
            self.infos.append(info)
            self.cond.notify_all()

    def count(self, state: LinkState) -> int:
        with self.cond:
            return sum(s is state for s, _ in self.states)

    def last(self, state: LinkState) -> float:
        with self.cond:
            return next(t for s, t in reversed(self.states) if s is state)


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def _until(done: Callable[[], bool], progress: Callable[[], Any]) -> bool:
    """Wait until ``done()``; give up (False) only after ``STALL_S`` without ``progress()``
    changing."""
    last, moved = progress(), time.monotonic()
    while not done():
        now = progress()
        if now != last:
            last, moved = now, time.monotonic()
        elif time.monotonic() - moved > STALL_S:
            return False
        time.sleep(0.01)
    return True


class _Window:
    """What the window does with a connection, headless: plots and a watch list."""

    def __init__(self, link: Connection, events: _Events) -> None:
        self.link = link
        self.events = events
        self.store = SampleStore()
        self.watch = WatchList()
        self.watch_values: list[int] = []
        self.foreign: list[str] = []  # errors that are not the link's own
        self.lock = threading.Lock()

    def done(self, what: str) -> Callable[[Any, BaseException | None], None]:
        def check(_result: Any, error: BaseException | None) -> None:
            if error is not None and not isinstance(error, LinkError):
                with self.lock:
                    self.foreign.append(f"{what}: {error!r}")
        return check

    def attach(self, info: LinkInfo) -> threading.Event:
        """On a new link: plots again (the window's ``configure_plots``, which empties the
        store for the new link's clock), the watch bound; set when the plots are set up."""
        configured = threading.Event()
        check = self.done("configure_plots")

        def done(result: Any, error: BaseException | None) -> None:
            check(result, error)
            configured.set()

        self.link.configure_plots(self.store, [ChannelSpec(COUNTER)], 10.0, done)
        self.watch = WatchList()
        self.watch.bind(info.program)
        self.watch.add_paths([COUNTER])
        return configured

    def refresh_watch(self) -> None:
        info = self.link.info
        if info is None or info.session is None:
            return
        plan = self.watch.plan(info.session)
        if plan is None:
            return
        watch, session = self.watch, info.session

        def applied(result: Any, error: BaseException | None) -> None:
            self.done("watch")(result, error)
            if error is None:
                watch.apply(session, plan, result)
                with self.lock:
                    self.watch_values.append(int(watch.entries[0].value))

        self.link.read_ranges(plan.ranges, applied, key="watch")

    def samples(self) -> int:
        return self.store.count(COUNTER)


def kill_restart_link(start: Callable[..., Any], elf: Path, map_path: Path | None, count: int,
                      *, log: Callable[[str], None] = print) -> tuple[Tally, RelinkFigures]:
    """``count`` kill-restarts of the firmware from ``start(listen=...)`` (which returns once it
    listens) under a ``Connection``."""
    tally = Tally("kill-restart under the link")
    figures = RelinkFigures()
    began = time.monotonic()
    crashed: list[str] = []
    old_hook = threading.excepthook

    def hook(args: threading.ExceptHookArgs) -> None:
        crashed.append(f"thread {args.thread.name if args.thread else '?'}: "
                       f"{args.exc_type.__name__}: {args.exc_value}")
        old_hook(args)

    threading.excepthook = hook
    firmware = start()
    address = firmware.url.removeprefix("socket://")
    events = _Events()
    link = Connection(retry_interval=RETRY_S, log_frames=False)
    link.subscribe(events)
    window = _Window(link, events)
    try:
        link.connect(LinkSettings(firmware.url, str(elf), str(map_path) if map_path else None))
        if not _until(lambda: events.count(LinkState.CONNECTED) >= 1 and bool(events.infos),
                      lambda: len(events.states)):
            tally.add("hang", "the first connect never completed")
            return tally, figures
        if not _resumed(window, events, 1):
            tally.add("hang", "plots or watch never started on the first link")
            return tally, figures
        baseline = (threading.active_count(), _open_fds())
        for k in range(1, count + 1):
            tally.tried += 1
            outcome, note = _one(k, firmware, start, address, window, events, figures)
            firmware = note.pop("firmware")
            errors = _errors(window, link, crashed)
            if errors and outcome == "clean":
                outcome, note["why"] = "crash", errors
            tally.add(outcome, f"kill {k}: {note.get('why', '')}")
            if outcome != "clean":
                log(f"relink: {outcome} at kill {k}: {note.get('why', '')}")
                break
        if figures.reconnect_s:
            figures.bound_s = RETRY_S + 3 * statistics.median(figures.reconnect_s)
            late = [(i + 1, r) for i, r in enumerate(figures.reconnect_s) if r > figures.bound_s]
            for kill, seconds in late:
                tally.clean -= 1
                tally.add("wrong", f"kill {kill}: reconnected after {seconds:.3f} s, over "
                                   f"the bound {figures.bound_s:.3f} s")
        # Whatever the old links had (reader threads, sockets) is gone once they are closed.
        _until(lambda: (threading.active_count(), _open_fds()) <= baseline,
               lambda: (threading.active_count(), _open_fds()))
        figures.threads = (baseline[0], threading.active_count())
        figures.fds = (baseline[1], _open_fds())
        if figures.threads[1] > figures.threads[0] or figures.fds[1] > figures.fds[0]:
            tally.add("wrong", f"leak: threads {figures.threads}, fds {figures.fds}")
    finally:
        link.stop()
        firmware.stop()
        threading.excepthook = old_hook
        tally.seconds = time.monotonic() - began
    return tally, figures


def _resumed(window: _Window, events: _Events, links: int) -> bool:
    """Plots and watch resumed on link number ``links``: samples keep coming, a fresh value."""
    if not _until(lambda: len(events.infos) >= links, lambda: len(events.states)):
        return False
    configured = window.attach(events.infos[links - 1])
    if not _until(configured.is_set, lambda: len(events.states)):
        return False
    samples = window.samples()
    with window.lock:
        values = len(window.watch_values)

    def fresh() -> bool:
        with window.lock:
            got = len(window.watch_values) > values
        if not got:
            window.refresh_watch()
        return got

    return _until(lambda: window.samples() >= samples + SETTLE_SAMPLES,
                  window.samples) and _until(fresh, lambda: len(window.watch_values))


def _one(k: int, firmware: Any, start: Callable[..., Any], address: str, window: _Window,
         events: _Events, figures: RelinkFigures) -> tuple[str, dict[str, Any]]:
    lost_before = events.count(LinkState.RECONNECTING)
    connected_before = events.count(LinkState.CONNECTED)
    killed = time.monotonic()
    firmware.kill()
    note: dict[str, Any] = {"firmware": firmware}
    if not _until(lambda: events.count(LinkState.RECONNECTING) > lost_before,
                  lambda: len(events.states)):
        note["why"] = "the lost link was never noticed"
        return "wrong", note
    figures.noticed_s.append(events.last(LinkState.RECONNECTING) - killed)
    firmware = start(listen=address)
    note["firmware"] = firmware
    listening = time.monotonic()
    if not _until(lambda: events.count(LinkState.CONNECTED) > connected_before,
                  lambda: len(events.states)):
        note["why"] = f"no reconnect ({len(events.states)} states)"
        return "hang", note
    figures.reconnect_s.append(events.last(LinkState.CONNECTED) - listening)
    if not _resumed(window, events, connected_before + 1):
        note["why"] = f"plots or watch did not resume ({window.samples()} samples)"
        return "hang", note
    return "clean", note


def _errors(window: _Window, link: Connection, crashed: list[str]) -> str:
    with window.lock:
        foreign = list(window.foreign)
    internal = [entry.text for entry in link.log.since(0)
                if entry.kind == KIND_EVENT and "internal error" in entry.text]
    return "; ".join(foreign + crashed + internal)
