"""What a loaded machine gave a thread: its CPU time and its time kept waiting for a CPU.

On a shared 2-core machine a test's threads get what is left by other jobs, so a rate over
wall time measures the machine. Linux counts per thread, in ``/proc/self/task/TID/schedstat``,
the time it ran and the time it was runnable but waiting on a run queue; ``ThreadClock``
takes the difference of both over an interval, so a test can state a rate per second the
thread ran (how fast the code is) or per second it wanted to run (how fast it was allowed
to be), and tell a thread that slept (paced itself) from one that was kept off the CPU.
``wait_given`` is ``qtbot.waitUntil`` with its timeout counted in that time (the window's
threads': the GUI thread, the link worker, the simulated robot and its sampler).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def _schedstat(native_id: int) -> tuple[float, float]:
    """(seconds run, seconds waited on a run queue) of thread ``native_id`` so far."""
    fields = Path(f"/proc/self/task/{native_id}/schedstat").read_text().split()
    return int(fields[0]) / 1e9, int(fields[1]) / 1e9


def thread_named(name: str) -> threading.Thread:
    """The one live thread called ``name`` (fails the test when there is none)."""
    found = [t for t in threading.enumerate() if t.name == name and t.is_alive()]
    assert len(found) == 1, f"threads named {name!r}: {found}"
    return found[0]


@dataclass
class Interval:
    wall_s: float
    run_s: float  # on a CPU
    waited_s: float  # runnable, kept waiting for a CPU by other work (the longest of theirs)
    waited_total_s: float = 0.0  # the sum of their waits: what a chain of hand-offs lost

    @property
    def busy(self) -> float:
        """Share of the interval the thread wanted a CPU (ran or waited for one)."""
        return (self.run_s + self.waited_s) / self.wall_s

    @property
    def allowed_s(self) -> float:
        """Wall time less what the thread spent waiting for a CPU."""
        return self.wall_s - self.waited_s


class ThreadClock:
    """Measures ``threads`` (or the calling thread) from ``start()`` to ``stop()``; an
    ``Interval``'s run time sums over them, its wait is the longest of theirs (threads working
    side by side are held up by the one kept waiting longest), its total wait their sum (a
    request handed from thread to thread waits for each in turn); a thread that ended no
    longer counts."""

    def __init__(self, *threads: threading.Thread) -> None:
        self.ids = [t.native_id for t in threads] or [threading.get_native_id()]
        self._start: tuple[float, list[tuple[float, float]]] | None = None

    def _now(self) -> tuple[float, list[tuple[float, float]]]:
        stats = []
        for native_id in self.ids:
            try:
                stats.append(_schedstat(native_id))  # type: ignore[arg-type]
            except OSError:  # the thread is gone
                stats.append((0.0, 0.0))
        return time.monotonic(), stats

    def start(self) -> ThreadClock:
        self._start = self._now()
        return self

    def stop(self) -> Interval:
        assert self._start is not None, "start() first"
        (wall0, before), (wall1, after) = self._start, self._now()
        runs = [max(0.0, b[0] - a[0]) for a, b in zip(before, after, strict=True)]
        waits = [max(0.0, b[1] - a[1]) for a, b in zip(before, after, strict=True)]
        return Interval(wall1 - wall0, sum(runs), max(waits), sum(waits))


# The threads a window's progress depends on; the GUI thread is the one waiting.
WINDOW_THREADS = ("link-worker", "fwsim-runner", "body-sampler", "target-reader")


def wait_given(qtbot: Any, callback: Callable[[], Any], *, timeout: int = 5000) -> None:
    """``qtbot.waitUntil`` whose ``timeout`` (ms) counts the time the window's threads were
    given: wall time less the longest wait for a CPU among them. Unloaded that is the wall
    time; beside a CPU-bound job the same work gets the same allowance, not half of it."""
    from pytestqt.exceptions import TimeoutError as QtTimeoutError

    threads = [t for t in threading.enumerate() if t.name in WINDOW_THREADS and t.is_alive()]
    clock = ThreadClock(threading.current_thread(), *threads).start()
    while True:
        try:
            result = callback()
        except AssertionError:
            if clock.stop().allowed_s * 1000 > timeout:
                raise
            result = False
        else:
            result = True if result is None else result
        if result:
            return
        got = clock.stop()
        if got.allowed_s * 1000 > timeout:
            raise QtTimeoutError(f"waitUntil timed out in {timeout} milliseconds of the "
                                 f"threads' time ({got.wall_s:.1f} s of wall time, "
                                 f"{got.waited_s:.1f} s kept waiting for a CPU)")
        qtbot.wait(10)
