"""Min/max pyramids of a recorded column: a zoomed-out window drawn in time that follows pixels.

The plots reduce a window to min/max pixel columns (``decimate_run``); over a recording seen
whole that scans every sample of every curve each time the window moves: 600,000 per curve
for ten minutes at 1 kHz, some milliseconds each. ``Pyramid`` keeps, per column, levels of
min/max pairs: 16 samples per bucket at the first, four times as many at each next, each
bucket's minimum and maximum with their times, in time order. A window whose pixel columns
hold at least two buckets of a level is reduced from that level (columns rounded up to whole
buckets, so they stay aligned to absolute sample indices as the window slides) with the
partial buckets at its two ends reduced from the samples: the same min/max envelope, from a
sixteenth of the points or fewer. Since the columns stay aligned, a window that slides keeps
most of them: each source (the samples, each level) remembers the whole columns it last
reduced, and the next window reduces only the columns it has that those lacked (a sweep
across the recording, a drag: each frame costs what it uncovered, not the whole window).
``ColumnStore`` is the ``SampleStore`` of a recording (its
rings are the recording's arrays, ``add_column``; never appended to) that answers
``decimated`` so, building a channel's pyramid the first time a window needs it; a window
too short for the first level is reduced from the samples as before.
"""

from __future__ import annotations

from collections.abc import Hashable

import numpy as np

from workbench.acquire.buffers import SampleStore
from workbench.acquire.decimate import column_size, decimate_run

FIRST = 16  # samples per bucket at the first level
FACTOR = 4  # buckets of a level per bucket of the next
MIN_BUCKETS = 8  # a level of fewer buckets is not worth keeping


def column_arrays(store: SampleStore, key: Hashable) -> tuple[np.ndarray, np.ndarray] | None:
    """The arrays of a channel put in by ``add_column`` (no copy); None without it."""
    with store._lock:
        ring = store._rings.get(key)
        if ring is None:
            return None
        if ring.count < ring.capacity or ring.head != 0:  # a ring that was appended to
            return ring.view()
        return ring.t, ring.v


def _pairs(t: np.ndarray, v: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Each run of ``width`` points reduced to its minimum and maximum, in time order."""
    count = len(v) // width
    tv, vv = t[:count * width].reshape(count, width), v[:count * width].reshape(count, width)
    lo, hi = vv.argmin(axis=1), vv.argmax(axis=1)
    rows = np.arange(count)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    out_t, out_v = np.empty(2 * count), np.empty(2 * count)
    out_t[0::2], out_t[1::2] = tv[rows, first], tv[rows, second]
    out_v[0::2], out_v[1::2] = vv[rows, first], vv[rows, second]
    return out_t, out_v


class _Columns:
    """``decimate_run`` of one source (times and values), remembering the last whole columns
    it reduced: the same arrays as ``decimate_run(t[lo:hi], v[lo:hi], lo, per)``, with the
    columns it shares with the last call (same ``per``) taken from that call's result."""

    def __init__(self, t: np.ndarray, v: np.ndarray) -> None:
        self.t, self.v = t, v
        self.last: tuple[int, int, int, np.ndarray, np.ndarray] | None = None
        self.reduced = 0  # samples reduced by the last call (for tests)

    def run(self, lo: int, hi: int, per: int) -> tuple[np.ndarray, np.ndarray]:
        t, v = self.t, self.v
        c0, c1 = -(-lo // per), hi // per  # the whole columns inside [lo, hi)
        if per <= 1 or c1 <= c0:
            self.reduced = hi - lo
            return decimate_run(t[lo:hi], v[lo:hi], lo, per)
        self.reduced = (c0 * per - lo) + (hi - c1 * per)
        middle = self._whole(c0, c1, per)
        if c0 * per == lo and c1 * per == hi:  # new arrays, as decimate_run's: not the memory
            return middle[0].copy(), middle[1].copy()
        parts = [decimate_run(t[lo:c0 * per], v[lo:c0 * per], lo, per)] if lo < c0 * per else []
        parts.append(middle)
        if c1 * per < hi:
            parts.append(decimate_run(t[c1 * per:hi], v[c1 * per:hi], c1 * per, per))
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def _reduce(self, c0: int, c1: int, per: int) -> tuple[np.ndarray, np.ndarray]:
        self.reduced += (c1 - c0) * per
        a, b = c0 * per, c1 * per
        return decimate_run(self.t[a:b], self.v[a:b], a, per)

    def _whole(self, c0: int, c1: int, per: int) -> tuple[np.ndarray, np.ndarray]:
        last = self.last
        if last is None or last[0] != per or min(c1, last[2]) <= max(c0, last[1]):
            out = self._reduce(c0, c1, per)
        else:
            _per, k0, k1, kt, kv = last
            o0, o1 = max(c0, k0), min(c1, k1)  # two points a whole column
            parts = [self._reduce(c0, o0, per)] if c0 < o0 else []
            parts.append((kt[2 * (o0 - k0):2 * (o1 - k0)], kv[2 * (o0 - k0):2 * (o1 - k0)]))
            if o1 < c1:
                parts.append(self._reduce(o1, c1, per))
            out = (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
        self.last = (per, c0, c1, *out)
        return out


class Pyramid:
    """One column's levels: ``(bucket size in samples, times, values)``, two points a bucket."""

    def __init__(self, t: np.ndarray, v: np.ndarray) -> None:
        self.t, self.v = t, v
        self.levels: list[tuple[int, np.ndarray, np.ndarray]] = []
        self.samples = _Columns(t, v)
        self.sources: dict[int, _Columns] = {}  # a level's (by its bucket size)
        if len(v) // FIRST < MIN_BUCKETS:
            return
        bucket = FIRST
        lt, lv = _pairs(t, v, FIRST)
        while len(lv) // 2 >= MIN_BUCKETS:
            self.levels.append((bucket, lt, lv))
            bucket *= FACTOR
            lt, lv = _pairs(lt, lv, 2 * FACTOR)  # a bucket's extremes are among its pairs'

    def decimated(self, t0: float | None, t1: float | None, columns: int
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The samples with ``t0 <= t <= t1`` as at most about ``columns`` min/max columns."""
        t, v = self.t, self.v
        lo = 0 if t0 is None else int(np.searchsorted(t, t0, "left"))
        hi = len(t) if t1 is None else int(np.searchsorted(t, t1, "right"))
        if hi <= lo:
            return np.empty(0), np.empty(0)
        per = column_size(hi - lo, columns)
        level = next((lvl for lvl in reversed(self.levels) if 2 * lvl[0] <= per), None)
        if level is None:
            return self.samples.run(lo, hi, per)
        bucket, lt, lv = level
        per = -(-per // bucket) * bucket  # whole buckets: columns aligned as the window moves
        b0, b1 = -(-lo // bucket), min(hi // bucket, len(lv) // 2)
        if b1 <= b0:
            return decimate_run(t[lo:hi], v[lo:hi], lo, per)
        parts = []
        if lo < b0 * bucket:
            parts.append(decimate_run(t[lo:b0 * bucket], v[lo:b0 * bucket], lo, per))
        source = self.sources.get(bucket)
        if source is None:
            source = self.sources[bucket] = _Columns(lt, lv)
        parts.append(source.run(2 * b0, 2 * b1, 2 * per // bucket))
        if b1 * bucket < hi:
            parts.append(decimate_run(t[b1 * bucket:hi], v[b1 * bucket:hi], b1 * bucket, per))
        if len(parts) == 1:
            return parts[0]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


class ColumnStore(SampleStore):
    """A recording's ``SampleStore``: ``decimated`` through each channel's ``Pyramid``."""

    def __init__(self) -> None:
        super().__init__()
        self._pyramids: dict[Hashable, Pyramid | None] = {}

    def pyramid(self, key: Hashable) -> Pyramid | None:
        if key not in self._pyramids:
            arrays = column_arrays(self, key)
            self._pyramids[key] = None if arrays is None else Pyramid(*arrays)
        return self._pyramids[key]

    def decimated(self, key: Hashable, t0: float | None, t1: float | None, columns: int
                  ) -> tuple[np.ndarray, np.ndarray]:
        pyramid = self.pyramid(key)
        if pyramid is None:
            return super().decimated(key, t0, t1, columns)
        return pyramid.decimated(t0, t1, columns)

    def add(self, key: Hashable, capacity: int) -> None:
        super().add(key, capacity)
        self._pyramids.pop(key, None)  # a channel made anew: its pyramid too
