"""Statistics of a recorded column over any window, in time that follows blocks, not samples.

The offline plots show min, max, mean, standard deviation and RMS between the cursors, which
over a ten-minute, 1 kHz recording is up to 600,000 samples per curve: copied and reduced on
every cursor move that is tens of milliseconds for 32 curves. ``BlockStats`` reduces a
column once to blocks of ``BLOCK`` samples (count, min, max, mean and the sum of squared
deviations from it) and answers a window from the partial blocks at its two ends, reduced as
they are, and the whole blocks between, combined with the pairwise update of Chan et al.
(means and squared deviations, not raw sums of squares, so a large offset does not cancel
the variance away). A NaN in the window makes every figure NaN, as ``analysis.statistics``
does on the samples themselves. ``ColumnStats`` keeps one ``BlockStats`` per channel of a
store, built when first asked for, and answers with ``analysis.Statistics`` (scaled).
"""

from __future__ import annotations

import math
from collections.abc import Hashable

import numpy as np

from workbench.acquire.buffers import SampleStore
from workbench.plots.analysis import Statistics

from .pyramid import column_arrays

BLOCK = 1024


class BlockStats:
    """One column's block summaries; ``window(t0, t1)`` its statistics over a window."""

    def __init__(self, t: np.ndarray, v: np.ndarray, block: int = BLOCK) -> None:
        if len(t) != len(v):
            raise ValueError(f"{len(t)} times for {len(v)} values")
        self.t, self.v, self.block = t, v, block
        full = len(v) // block
        rows = np.asarray(v[:full * block], dtype=np.float64).reshape(full, block)
        self.mins = rows.min(axis=1) if full else np.empty(0)
        self.maxs = rows.max(axis=1) if full else np.empty(0)
        self.means = rows.mean(axis=1) if full else np.empty(0)
        self.m2 = (((rows - self.means[:, None]) ** 2).sum(axis=1) if full
                   else np.empty(0))

    def window(self, t0: float | None, t1: float | None) -> Statistics | None:
        """Statistics of the samples with ``t0 <= t <= t1`` (None: there are none)."""
        if t0 is not None and t1 is not None and t1 < t0:
            t0, t1 = t1, t0
        lo = 0 if t0 is None else int(np.searchsorted(self.t, t0, "left"))
        hi = len(self.t) if t1 is None else int(np.searchsorted(self.t, t1, "right"))
        if hi <= lo:
            return None
        b = self.block
        first, last = -(-lo // b), hi // b  # the whole blocks inside [lo, hi)
        if last - first < 2:
            return _direct(self.v[lo:hi])
        means = self.means[first:last]
        n = float((last - first) * b)
        mean = float(means.mean())
        m2 = float(self.m2[first:last].sum() + b * np.square(means - mean).sum())
        low, high = float(self.mins[first:last].min()), float(self.maxs[first:last].max())
        for part in (self.v[lo:first * b], self.v[last * b:hi]):
            if len(part):
                k, part_mean = float(len(part)), float(part.mean())
                part_m2 = float(np.square(part - part_mean).sum())
                delta = part_mean - mean
                total = n + k
                mean += delta * k / total
                m2 += part_m2 + delta * delta * n * k / total
                n = total
                # np.minimum, not min(): a NaN in either must win, as it does in the samples
                low = float(np.minimum(low, part.min()))
                high = float(np.maximum(high, part.max()))
        var = m2 / n
        return Statistics(int(n), low, high, mean, math.sqrt(var) if var >= 0 else math.nan,
                          math.sqrt(var + mean * mean) if var >= 0 else math.nan)


def _direct(w: np.ndarray) -> Statistics:
    mean = float(w.mean())
    return Statistics(len(w), float(w.min()), float(w.max()), mean, float(w.std()),
                      float(math.sqrt(float(np.mean(w * w)))))


def scaled(s: Statistics, scale: float, offset: float) -> Statistics:
    """``s`` of the values shown as ``v * scale + offset``."""
    if scale == 1.0 and offset == 0.0:
        return s
    lo, hi = s.minimum * scale + offset, s.maximum * scale + offset
    mean = s.mean * scale + offset
    std = s.std * abs(scale)
    return Statistics(s.count, min(lo, hi), max(lo, hi), mean, std,
                      math.sqrt(mean * mean + std * std))


class ColumnStats:
    """Block statistics of a store's channels (a recording's: they never grow), per channel
    built when first asked for; ``statistics`` has the signature the plots' read-out takes."""

    def __init__(self, store: SampleStore) -> None:
        self.store = store
        self._columns: dict[Hashable, BlockStats | None] = {}

    def column(self, key: Hashable) -> BlockStats | None:
        if key not in self._columns:
            arrays = column_arrays(self.store, key)
            self._columns[key] = None if arrays is None else BlockStats(*arrays)
        return self._columns[key]

    def statistics(self, key: Hashable, t0: float | None, t1: float | None,
                   scale: float = 1.0, offset: float = 0.0) -> Statistics | None:
        column = self.column(key)
        s = None if column is None else column.window(t0, t1)
        return None if s is None else scaled(s, scale, offset)
