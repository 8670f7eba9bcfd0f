"""Run Python's cyclic garbage collector in the GUI thread only, in steps too short to feel.

The collector runs in whichever thread happens to allocate when a threshold is crossed. If that
is a worker thread (the link worker, the simulated robot, a sampler) and the garbage holds Qt
objects, their C++ destructors run there: they take Qt's object locks and then wait for the GIL,
while the GUI thread, holding the GIL, waits for those same locks — a deadlock seen in practice.
So automatic collection is switched off and the GUI thread collects on a timer instead; plain
reference counting still frees everything that is not in a cycle at once.

A full collection walks every object the process holds: with an ELF's program and the window's
plots loaded, some 110,000 of them, 55-60 ms of the GUI thread each time, more than the 50 ms a
user may wait for an answer. So each tick collects the young generations only (what was made
since the last tick, a fraction of a millisecond), and ``settle`` collects everything once and
then freezes the survivors (``gc.freeze``), so that the full collections every ``FULL_EVERY``
ticks walk only what came after. It runs once the window is up and at least every
``SETTLE_EVERY_S``, when the cycles that frozen objects have become part of are reclaimed;
once a connection's program and panels are built, ``freeze`` freezes them without the full
collection (which, with a program loaded, would itself take the 55-60 ms).
"""

from __future__ import annotations

import gc
import time

from PySide6.QtCore import QObject, QTimer

COLLECT_INTERVAL_MS = 1000
FULL_EVERY = 30  # ticks between full collections (of what is not frozen)
SETTLE_AT_START_MS = 5000
SETTLE_EVERY_S = 600.0  # the frozen objects' cycles are reclaimed at least this often

_installed = False
_settled_at = 0.0


class _Collector:
    def __init__(self) -> None:
        self.ticks = 0

    def tick(self) -> None:
        self.ticks += 1
        if time.monotonic() - _settled_at > SETTLE_EVERY_S:
            settle()
        elif self.ticks % FULL_EVERY == 0:
            gc.collect()
        else:
            gc.collect(1)


def collect_in_gui_thread(parent: QObject, interval_ms: int = COLLECT_INTERVAL_MS) -> QTimer:
    """Disable automatic collection and collect every ``interval_ms`` from ``parent``'s thread."""
    global _installed, _settled_at
    gc.disable()
    _installed = True
    _settled_at = time.monotonic()
    collector = _Collector()
    timer = QTimer(parent)
    timer.setInterval(interval_ms)
    timer.timeout.connect(collector.tick)
    timer._collector = collector  # type: ignore[attr-defined]  # lives as long as the timer
    timer.start()
    # The window's own widgets, built by then, are the first long-lived objects to freeze.
    QTimer.singleShot(SETTLE_AT_START_MS, parent, settle)
    return timer


def freeze() -> None:
    """Freeze what lives now (after the young generations are collected), so that later full
    collections skip it: the cheap half of ``settle``, for right after a big build (the
    program and panels of a connection). What was garbage among the older objects stays
    until the next ``settle``. A no-op unless ``collect_in_gui_thread`` is installed."""
    if not _installed:
        return
    gc.collect(1)
    gc.freeze()


def settle() -> None:
    """Collect everything once and freeze what survives, so that later full collections skip
    it; a no-op unless ``collect_in_gui_thread`` runs this process's collections (a test
    suite that collects on its own must not have objects frozen under it)."""
    global _settled_at
    if not _installed:
        return
    _settled_at = time.monotonic()
    gc.unfreeze()
    gc.collect()
    gc.freeze()
