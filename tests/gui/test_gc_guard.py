"""The GUI thread's garbage collections stay short (gc_guard): young generations each tick, the
long-lived objects frozen out of the full collections (``settle``, and the cheap ``freeze`` once
a connection's panels are built).

A full collection of the window on sim:// walked some 110,000 objects: 55-60 ms of the GUI
thread, once a second, over the 50 ms bound of issue 16.
"""

from __future__ import annotations

import gc
import time
import weakref

import pytest
from PySide6.QtCore import QObject

from workbench.gui import gc_guard
from workbench.model.link_worker import LinkSettings


class Node:
    def __init__(self) -> None:
        self.partner: Node | None = None


def cycle() -> weakref.ref[Node]:
    a, b = Node(), Node()
    a.partner, b.partner = b, a
    return weakref.ref(a)


def full_collection_ms() -> float:
    started = time.thread_time()
    gc.collect()
    return (time.thread_time() - started) * 1000.0


@pytest.fixture
def guard(qtbot, monkeypatch):
    """The guard installed as the window's entry point installs it; undone afterwards (the
    suite collects on its own, and nothing may stay frozen under it)."""
    monkeypatch.setattr(gc_guard, "_installed", False)
    monkeypatch.setattr(gc_guard, "_settled_at", 0.0)
    parent = QObject()
    timer = gc_guard.collect_in_gui_thread(parent, interval_ms=20)
    yield timer
    timer.stop()
    gc.unfreeze()
    gc.collect()


def test_a_tick_collects_young_cycles_and_settle_freezes_the_old(qtbot, guard) -> None:
    heap = [{"k": [k]} for k in range(300_000)]  # long-lived containers, as a program's
    before_ms = min(full_collection_ms() for _ in range(3))
    gc_guard.settle()
    assert gc.get_freeze_count() >= len(heap)
    after_ms = min(full_collection_ms() for _ in range(3))
    assert after_ms < before_ms / 4, (before_ms, after_ms)
    young = cycle()
    qtbot.waitUntil(lambda: young() is None, timeout=2000)  # a tick took it
    # A cycle frozen while still in use, then let go, waits for the next settle.
    node = Node()
    node.partner = Node()
    node.partner.partner = node
    kept = weakref.ref(node)
    gc_guard.settle()
    del node  # garbage now, but frozen
    for _ in range(3):  # ticks, called here: no event loop, so no other window's settle
        guard._collector.tick()
    gc.collect(1)
    assert kept() is not None  # frozen: neither the ticks nor the young collections see it
    gc_guard.settle()
    assert kept() is None  # the next settle does
    del heap


def test_freeze_after_a_build_is_cheap_and_takes_the_young_garbage_first(qtbot, guard) -> None:
    heap = [{"k": [k]} for k in range(300_000)]
    full_ms = min(full_collection_ms() for _ in range(3))
    young = cycle()
    started = time.thread_time()
    gc_guard.freeze()
    freeze_ms = (time.thread_time() - started) * 1000.0
    assert young() is None  # collected, not frozen
    assert gc.get_freeze_count() >= len(heap)
    assert freeze_ms < full_ms / 4, (freeze_ms, full_ms)
    assert full_collection_ms() < full_ms / 4  # and the full collections skip the heap now
    del heap


def test_the_window_freezes_its_objects_after_a_connect(qtbot, guard, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    qtbot.waitUntil(lambda: window.bridge.info is not None, timeout=30_000)
    qtbot.waitUntil(lambda: gc.get_freeze_count() > 10_000, timeout=10_000)
    frozen = gc.get_freeze_count()
    objects = len(gc.get_objects())  # those not frozen
    assert objects < frozen / 2, (objects, frozen)
