"""A stream sink for tests, shared by the plots and the Cortex-M suites.

It keeps every block a ``Streamer`` delivers and lets a test wait, with a deadline, until a
number of samples has arrived. (A module of its own with a unique name: the ``conftest``
modules of the test folders all share the name ``conftest``.)
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest


class Collector:
    """Keeps every delivered block of target times and samples."""

    def __init__(self, deadline_s: float = 10.0) -> None:
        self.deadline_s = deadline_s
        self.times: list[np.ndarray] = []
        self.samples: list[np.ndarray] = []
        self.cond = threading.Condition()

    def __call__(self, handle, times, samples) -> None:  # type: ignore[no-untyped-def]
        with self.cond:
            self.times.append(times.copy())
            self.samples.append(samples.copy())
            self.cond.notify_all()

    def count(self) -> int:
        return sum(len(t) for t in self.times)

    def wait_for(self, n: int) -> None:
        deadline = time.monotonic() + self.deadline_s
        with self.cond:
            while self.count() < n:
                left = deadline - time.monotonic()
                if left <= 0:
                    pytest.fail(f"only {self.count()} of {n} samples arrived in "
                                f"{self.deadline_s} s")
                self.cond.wait(left)
