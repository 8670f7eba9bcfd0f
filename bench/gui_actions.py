"""What each action of the GUI thread cost: its own CPU time, run-queue wait and blocked time.

On a shared machine a late heartbeat says little: with four programs on two cores the OS may
keep the GUI thread off the CPU for 100 ms although it had nothing to do but wait its turn.
``ActionMeter`` wraps ``QApplication.notify`` (every event Qt delivers on the GUI thread goes
through it: timer callbacks, queued signals from other threads, paints, input) and measures
each outermost delivery with three clocks: wall time (``perf_counter``), the thread's own CPU
time (``time.thread_time``) and, where Linux has it (``/proc/thread-self/schedstat``), the
time the thread sat runnable on the OS run queue. What is left of the wall time is the time
the thread was blocked: mostly waiting for the GIL held by another thread (the simulated robot,
the link reader, an experiment), which is the workbench's own doing, not the machine's. An
action's kind is the event type and the receiver (for a ``QTimer``, the class of its parent,
which names the panel, or the timer's object name; for a queued call, the receiver's class).
Nested deliveries (a paint inside an update request) are kept too, as a second table, by the
class that painted. The figures are the bench's: a real session runs without the wrapper.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shiboken6
from PySide6.QtCore import QEvent, QObject, QTimer
from PySide6.QtWidgets import QApplication

_SCHEDSTAT = "/proc/thread-self/schedstat"


def _run_queue_ns(handle: object) -> int | None:
    """Nanoseconds this thread has waited on the OS run queue, or ``None`` without schedstat."""
    if handle is None:
        return None
    handle.seek(0)  # type: ignore[attr-defined]
    fields = handle.read().split()  # type: ignore[attr-defined]
    return int(fields[1])


@dataclass
class Costs:
    """The costs (ms) of the actions of one kind."""

    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    queued: list[float] = field(default_factory=list)
    blocked: list[float] = field(default_factory=list)

    def add(self, wall: float, cpu: float, queued: float | None) -> None:
        self.wall.append(wall)
        self.cpu.append(cpu)
        q = 0.0 if queued is None else queued
        self.queued.append(q)
        self.blocked.append(max(0.0, wall - cpu - q))

    def merge(self, other: Costs) -> None:
        for name in ("wall", "cpu", "queued", "blocked"):
            getattr(self, name).extend(getattr(other, name))


def _stats(values: list[float]) -> tuple[float, float]:
    if not values:
        return 0.0, 0.0
    array = np.asarray(values)
    return float(array.max()), float(np.percentile(array, 99))


def _kind(receiver: QObject, event: QEvent) -> str:
    try:
        name = event.type().name
    except AttributeError:
        name = str(int(event.type()))
    if isinstance(receiver, QTimer):
        parent = receiver.parent()
        if parent is not None:
            return f"timer of {type(parent).__name__}"
        return f"timer {receiver.objectName() or '(no parent, no name)'}"
    return f"{name} → {type(receiver).__name__}"


def _rewrapped(stale: object) -> QObject | None:
    try:
        pointer = shiboken6.getCppPointer(stale)[0]
        fresh = shiboken6.wrapInstance(pointer, QObject)
    except (TypeError, ValueError, RuntimeError):
        return None
    return fresh if isinstance(fresh, QObject) else None


class MeteredApplication(QApplication):
    """A ``QApplication`` whose ``notify`` times every delivery (see the module docstring)."""

    meter: ActionMeter | None = None

    def notify(self, receiver: QObject, event: QEvent) -> bool:
        meter = self.meter
        if not isinstance(receiver, QObject):
            # PySide hands a DeferredDelete's receiver over under a stale wrapper of another
            # type (one of an event that lived at the same address); the C++ object is the
            # right one, so it is wrapped afresh as what it is.
            receiver = _rewrapped(receiver)
            if receiver is None:
                if meter is not None:
                    meter.undelivered += 1
                return False
        if meter is None or not meter.on:
            return QApplication.notify(self, receiver, event)
        # The kind is taken before delivery: a receiver may be gone after its event.
        try:
            kind = _kind(receiver, event)
        except RuntimeError:
            kind = "(deleted receiver)"
        return meter.around(lambda: QApplication.notify(self, receiver, event), receiver,
                            event, kind)


class ActionMeter:
    """Per phase and per kind of action, the costs of the GUI thread's outermost actions."""

    def __init__(self) -> None:
        self.on = False
        self.undelivered = 0  # events whose receiver PySide could not hand over as a QObject
        self.detail: str | None = None  # what a queued delivery ran (see name_deliveries)
        self.phase = ""
        self.outer: dict[str, dict[str, Costs]] = collections.defaultdict(
            lambda: collections.defaultdict(Costs))
        self.nested: dict[str, Costs] = collections.defaultdict(Costs)
        self._depth = 0
        try:
            self._stat = open(_SCHEDSTAT, "rb")  # noqa: SIM115  (read once per action)
        except OSError:
            self._stat = None

    def run_queue_s(self) -> float | None:
        """Seconds the GUI thread has waited on the OS run queue, ``None`` without schedstat."""
        queued = _run_queue_ns(self._stat)
        return None if queued is None else queued / 1e9

    def user(self, kind: str, action: Callable[[], object]) -> None:
        """Run ``action`` (what a user's drop or click would run) as a metered action."""
        self.around(action, None, None, kind)

    @property
    def has_run_queue(self) -> bool:
        return self._stat is not None

    def around(self, deliver: Callable[[], object], receiver: QObject | None,
               event: QEvent | None, kind: str | None = None) -> Any:
        self._depth += 1
        outermost = self._depth == 1
        queued0 = _run_queue_ns(self._stat) if outermost else None
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        try:
            return deliver()
        finally:
            wall = (time.perf_counter() - wall0) * 1000.0
            cpu = (time.thread_time() - cpu0) * 1000.0
            self._depth -= 1
            if kind is None:
                try:
                    kind = _kind(receiver, event)
                except RuntimeError:  # the receiver was deleted by its own event
                    kind = "(deleted receiver)"
            if outermost:
                if self.detail is not None:
                    kind, self.detail = f"{kind} ({self.detail})", None
                queued1 = _run_queue_ns(self._stat)
                queued = None if queued0 is None or queued1 is None \
                    else (queued1 - queued0) / 1e6
                self.outer[self.phase][kind].add(wall, cpu, queued)
            elif event is not None and event.type() == QEvent.Type.Paint:
                self.nested[kind].add(wall, cpu, None)

    def by_kind(self, phases: list[str]) -> dict[str, Costs]:
        merged: dict[str, Costs] = collections.defaultdict(Costs)
        for phase in phases:
            for kind, costs in self.outer.get(phase, {}).items():
                merged[kind].merge(costs)
        return merged

    def report(self, phases: list[str], bound_ms: float, top: int, title: str) -> list[str]:
        """Lines: the kinds of action with the largest own CPU time first."""
        merged = self.by_kind(phases)
        lines = [title,
                 f"  {'action':46} {'n':>6} {'cpu max':>8} {'cpu p99':>8} {'wall max':>8} "
                 f"{'queue':>7} {'blocked':>8} {'>bound':>7}"]
        rows = sorted(merged.items(), key=lambda kv: -max(kv[1].cpu, default=0.0))
        for kind, costs in rows[:top]:
            cpu_max, cpu_p99 = _stats(costs.cpu)
            wall_max, _ = _stats(costs.wall)
            # Of the action with the longest wall time: how its wall time divides.
            worst = int(np.argmax(costs.wall)) if costs.wall else 0
            over = sum(1 for c in costs.cpu if c > bound_ms)
            lines.append(f"  {kind[:46]:46} {len(costs.cpu):6d} {cpu_max:8.1f} {cpu_p99:8.1f} "
                         f"{wall_max:8.1f} {costs.queued[worst]:7.1f} "
                         f"{costs.blocked[worst]:8.1f} {over:7d}")
        return lines

    def summary(self, phases: list[str]) -> tuple[float, float, float, float, int]:
        """Over every action of ``phases``: (cpu max, cpu p99, wall max, wall p99, n)."""
        cpu: list[float] = []
        wall: list[float] = []
        for costs in self.by_kind(phases).values():
            cpu.extend(costs.cpu)
            wall.extend(costs.wall)
        return (*_stats(cpu), *_stats(wall), len(cpu))

    def split(self, phases: list[str]) -> tuple[float, float, float]:
        """Totals (s) over ``phases``: own CPU, run-queue wait, blocked."""
        merged = self.by_kind(phases).values()
        return (sum(sum(c.cpu) for c in merged) / 1000.0,
                sum(sum(c.queued) for c in merged) / 1000.0,
                sum(sum(c.blocked) for c in merged) / 1000.0)

    def nested_report(self, top: int) -> list[str]:
        lines = ["paints inside those actions, by widget (inclusive, own CPU):"]
        rows = sorted(self.nested.items(), key=lambda kv: -sum(kv[1].cpu))
        for kind, costs in rows[:top]:
            cpu_max, cpu_p99 = _stats(costs.cpu)
            lines.append(f"  {kind[:46]:46} {len(costs.cpu):6d} max {cpu_max:6.1f} ms, "
                         f"p99 {cpu_p99:6.1f} ms, total {sum(costs.cpu) / 1000:6.2f} s")
        return lines


def name_deliveries(meter: ActionMeter) -> None:
    """Name the link's deliveries to the GUI thread by the callback they run (a queued call to
    ``LinkBridge`` says nothing else); to be called before the window is built."""
    from workbench.gui.link_bridge import LinkBridge

    original = LinkBridge._deliver

    def deliver(self: LinkBridge, callback: Any, result: Any, error: BaseException | None
                ) -> None:
        name = getattr(callback, "__qualname__", type(callback).__name__)
        meter.detail = name.replace(".<locals>", "")
        original(self, callback, result, error)

    LinkBridge._deliver = deliver  # type: ignore[method-assign]
