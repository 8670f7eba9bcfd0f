"""Bounded per-channel ring buffers of (target time, value), shared by link and GUI threads.

The link thread appends whole blocks (a stream record, a poll) with ``append``; the GUI timer
takes what it will draw with ``decimated``, which clips to a time window with a binary search
on each of the ring's two segments and reduces it to min/max pixel columns on views of the
ring's storage (``decimate``), so neither a ten-minute history nor a zoomed-out view of all of
it costs more than the pixels drawn. ``view`` copies a window for statistics and export. One
lock guards all channels and is held for those reductions and copies, never for drawing.
Memory is fixed when a channel is added: ``capacity`` samples of two float64 each, the oldest
overwritten. ``peak_downsample`` reduces an array already copied the same way.
"""

from __future__ import annotations

import threading
from collections.abc import Hashable

import numpy as np

from .decimate import column_size, decimate_run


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

    def pieces(self, t0: float | None = None, t1: float | None = None
               ) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """Views (not copies) of the samples with ``t0 <= t <= t1``, in time order.

        Each piece is ``(times, values, absolute index of its first sample)``; a window that
        spans the ring's wrap comes in two pieces. Valid only until the next ``append``.
        """
        pieces = []
        before = self.total - self.count  # absolute index of the oldest sample held
        for seg in self._segments():
            t = self.t[seg]
            lo = 0 if t0 is None else int(np.searchsorted(t, t0, "left"))
            hi = len(t) if t1 is None else int(np.searchsorted(t, t1, "right"))
            if hi > lo:
                pieces.append((t[lo:hi], self.v[seg][lo:hi], before + lo))
            before += len(t)
        return pieces

    def view(self, t0: float | None = None, t1: float | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the samples with ``t0 <= t <= t1`` (all when the bounds are None)."""
        pieces = self.pieces(t0, t1)
        if not pieces:
            return np.empty(0), np.empty(0)
        return (np.concatenate([t for t, _, _ in pieces]),
                np.concatenate([v for _, v, _ in pieces]))

    def decimated(self, t0: float | None, t1: float | None, columns: int
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The window reduced to at most about ``columns`` min/max columns (new arrays)."""
        pieces = self.pieces(t0, t1)
        if not pieces:
            return np.empty(0), np.empty(0)
        per = column_size(sum(len(t) for t, _, _ in pieces), columns)
        parts = [decimate_run(t, v, first, per) for t, v, first in pieces]
        if len(parts) == 1:
            return parts[0]
        return np.concatenate([t for t, _ in parts]), np.concatenate([v for _, v in parts])

    def value_at(self, at: float) -> float | None:
        """The value held at time ``at``: the last sample not after it (None: none yet)."""
        for seg in reversed(self._segments()):
            i = int(np.searchsorted(self.t[seg], at, "right")) - 1
            if i >= 0:
                return float(self.v[seg][i])
        return None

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

    def decimated(self, key: Hashable, t0: float | None, t1: float | None, columns: int
                  ) -> tuple[np.ndarray, np.ndarray]:
        """``key``'s window as min/max columns, computed on the ring in place under the lock."""
        with self._lock:
            ring = self._rings.get(key)
            if ring is None:
                return np.empty(0), np.empty(0)
            return ring.decimated(t0, t1, columns)

    def value_at(self, key: Hashable, at: float) -> float | None:
        """``key``'s value held at time ``at`` (binary search: no copy of the history)."""
        with self._lock:
            ring = self._rings.get(key)
            return None if ring is None else ring.value_at(at)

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
