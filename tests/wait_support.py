"""Waiting on a condition with a deadline (never sleep-and-hope), for every test folder."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def wait_for(probe: Callable[[], T], what: str, deadline_s: float = 10.0) -> T:
    """Call ``probe`` until it returns something truthy; fail naming ``what`` after the deadline."""
    end = time.monotonic() + deadline_s
    while True:
        value = probe()
        if value:
            return value
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {deadline_s} s waiting for {what}")
        time.sleep(0.01)


def wait_for_progress(progress: Callable[[], int], target: int, what: str,
                      stall_s: float = 10.0) -> int:
    """Wait until ``progress()`` reaches ``target``, for as long as it keeps moving: fail
    naming ``what`` only when it has not moved for ``stall_s`` (a loaded machine is slow, a
    stuck one is stuck), so the deadline follows measured progress, not a guess of the
    whole run's length."""
    reached: list[int] = []

    def done() -> bool:
        reached[:] = [progress()]
        return reached[0] >= target

    wait_while_progressing(done, progress, f"{what} (to reach {target})", stall_s)
    return reached[0]


def wait_while_progressing(done: Callable[[], bool], progress: Callable[[], object], what: str,
                           stall_s: float = 10.0) -> None:
    """Wait until ``done()``, for as long as ``progress()`` keeps changing (a firmware's cycle
    counter, say): fail naming ``what`` only once it has stood still for ``stall_s``. A run
    of fixed target time takes longer on a loaded machine, never for ever."""
    last = progress()
    moved = time.monotonic()
    while not done():
        time.sleep(0.02)
        now = progress()
        if now != last:
            last, moved = now, time.monotonic()
        elif time.monotonic() - moved > stall_s:
            raise AssertionError(f"{what}: no progress for {stall_s} s (still at {last})")
