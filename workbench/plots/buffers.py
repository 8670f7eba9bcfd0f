"""Bounded per-channel ring buffers of (target time, value), shared by link and GUI threads.

The link thread appends whole blocks (a stream record, a poll) with ``append``; the GUI timer
takes what it will draw with ``view``, which clips to a time window with a binary search on
each of the ring's two segments, so a ten-minute history costs nothing when the view shows the
last ten seconds. One lock guards all channels and is held only for copies, never for drawing.
Memory is fixed when a channel is added: ``capacity`` samples of two float64 each, the oldest
overwritten. ``peak_downsample`` reduces a long view to the minimum and maximum of each pixel
column, so no spike disappears from the plot.
"""

from __future__ import annotations

import threading
from collections.abc import Hashable

import numpy as np


class RingBuffer:
    """One channel: ``capacity`` (time, value) pairs in arrival order. Not locked itself."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be positive, got {capacity}")
        self.capacity = capacity
        self.t = np.zeros(capacity)
        self.v = np.zeros(capacity)
        self.head = 0  # next index written
        self.count = 0
        self.total = 0  # samples ever appended

    def append(self, t: np.ndarray, v: np.ndarray) -> None:
        n = len(t)
        if n != len(v):
            raise ValueError(f"{n} times for {len(v)} values")
        self.total += n
        if n >= self.capacity:
            self.t[:] = t[-self.capacity :]
            self.v[:] = v[-self.capacity :]
            self.head, self.count = 0, self.capacity
            return
        first = min(n, self.capacity - self.head)
        self.t[self.head : self.head + first] = t[:first]
        self.v[self.head : self.head + first] = v[:first]
        rest = n - first
        if rest:
            self.t[:rest] = t[first:]
            self.v[:rest] = v[first:]
        self.head = (self.head + n) % self.capacity
        self.count = min(self.capacity, self.count + n)

    def _segments(self) -> list[slice]:
        start = (self.head - self.count) % self.capacity
        if self.count == 0:
            return []
        if start + self.count <= self.capacity:
            return [slice(start, start + self.count)]
        return [slice(start, self.capacity), slice(0, self.head)]

    def view(self, t0: float | None = None, t1: float | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the samples with ``t0 <= t <= t1`` (all when the bounds are None)."""
        ts, vs = [], []
        for seg in self._segments():
            t = self.t[seg]
            lo = 0 if t0 is None else int(np.searchsorted(t, t0, "left"))
            hi = len(t) if t1 is None else int(np.searchsorted(t, t1, "right"))
            if hi > lo:
                ts.append(t[lo:hi])
                vs.append(self.v[seg][lo:hi])
        if not ts:
            return np.empty(0), np.empty(0)
        return np.concatenate(ts), np.concatenate(vs)

    def last_time(self) -> float | None:
        return None if self.count == 0 else float(self.t[(self.head - 1) % self.capacity])

    def clear(self) -> None:
        self.head = self.count = 0


class SampleStore:
    """Named ring buffers under one lock; see the module docstring. Thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._rings: dict[Hashable, RingBuffer] = {}
        self.generation = 0  # bumped on every append: the GUI redraws only when it moved

    def add(self, key: Hashable, capacity: int) -> None:
        """Create (or resize, dropping its history) the channel ``key``."""
        with self._lock:
            ring = self._rings.get(key)
            if ring is None or ring.capacity != capacity:
                self._rings[key] = RingBuffer(capacity)

    def remove(self, key: Hashable) -> None:
        with self._lock:
            self._rings.pop(key, None)

    def keys(self) -> list[Hashable]:
        with self._lock:
            return list(self._rings)

    def __contains__(self, key: Hashable) -> bool:
        with self._lock:
            return key in self._rings

    def append(self, key: Hashable, t: np.ndarray, v: np.ndarray) -> bool:
        """Append to ``key``; False (nothing stored) if the channel is gone."""
        with self._lock:
            ring = self._rings.get(key)
            if ring is None:
                return False
            ring.append(t, v)
            self.generation += 1
            return True

    def view(self, key: Hashable, t0: float | None = None, t1: float | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        with self._lock:
            ring = self._rings.get(key)
            if ring is None:
                return np.empty(0), np.empty(0)
            return ring.view(t0, t1)

    def last_time(self) -> float | None:
        """The newest sample time over every channel."""
        with self._lock:
            times = [r.last_time() for r in self._rings.values()]
        times = [t for t in times if t is not None]
        return max(times) if times else None

    def count(self, key: Hashable) -> int:
        with self._lock:
            ring = self._rings.get(key)
            return 0 if ring is None else ring.count

    def total(self, key: Hashable) -> int:
        with self._lock:
            ring = self._rings.get(key)
            return 0 if ring is None else ring.total

    def clear(self) -> None:
        with self._lock:
            for ring in self._rings.values():
                ring.clear()
            self.generation += 1

    def nbytes(self) -> int:
        with self._lock:
            return sum(r.t.nbytes + r.v.nbytes for r in self._rings.values())


def peak_downsample(t: np.ndarray, v: np.ndarray, buckets: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """At most ``2 * buckets`` points keeping each bucket's minimum and maximum, in order."""
    n = len(t)
    if buckets < 1 or n <= 2 * buckets:
        return t, v
    per = n // buckets
    used = per * buckets
    tv = t[:used].reshape(buckets, per)
    vv = v[:used].reshape(buckets, per)
    lo = vv.argmin(axis=1)
    hi = vv.argmax(axis=1)
    rows = np.arange(buckets)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    out_t = np.empty(2 * buckets)
    out_v = np.empty(2 * buckets)
    out_t[0::2] = tv[rows, first]
    out_t[1::2] = tv[rows, second]
    out_v[0::2] = vv[rows, first]
    out_v[1::2] = vv[rows, second]
    if used < n:  # the ragged tail: keep its extremes too, so the newest samples show
        tail_t, tail_v = t[used:], v[used:]
        i, j = sorted((int(tail_v.argmin()), int(tail_v.argmax())))
        out_t = np.concatenate([out_t, tail_t[[i, j]]])
        out_v = np.concatenate([out_v, tail_v[[i, j]]])
    return out_t, out_v
