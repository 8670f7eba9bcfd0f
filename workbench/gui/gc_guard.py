"""Run Python's cyclic garbage collector in the GUI thread only.

The collector runs in whichever thread happens to allocate when a threshold is crossed. If that
is a worker thread (the link worker, the simulated robot, a sampler) and the garbage holds Qt
objects, their C++ destructors run there: they take Qt's object locks and then wait for the GIL,
while the GUI thread, holding the GIL, waits for those same locks — a deadlock seen in practice.
So automatic collection is switched off and the GUI thread collects on a timer instead; plain
reference counting still frees everything that is not in a cycle at once.
"""

from __future__ import annotations

import gc

from PySide6.QtCore import QObject, QTimer

COLLECT_INTERVAL_MS = 1000


def collect_in_gui_thread(parent: QObject, interval_ms: int = COLLECT_INTERVAL_MS) -> QTimer:
    """Disable automatic collection and collect every ``interval_ms`` from ``parent``'s thread."""
    gc.disable()
    timer = QTimer(parent)
    timer.setInterval(interval_ms)
    timer.timeout.connect(gc.collect)
    timer.start()
    return timer
