"""Min/max decimation of one contiguous run of samples to pixel columns, without copying it.

A plot column is ``per`` consecutive samples; each keeps its minimum and its maximum, in time
order, so no spike disappears however long the history drawn. Columns are aligned to the
samples' absolute index (how many the channel ever received) rather than to the start of the
view, so as the live window scrolls every column keeps the same samples and the curve does not
shimmer. The full columns are reduced on a reshaped *view* of the ring buffer's storage: the
only arrays allocated are the output's, a few times the pixel width. A NaN in a column wins
both its minimum and its maximum (numpy's arg-reductions propagate it), so the curve shows a
gap there instead of hiding that the value was not a number.
"""

from __future__ import annotations

import math

import numpy as np


def column_size(samples: int, columns: int) -> int:
    """Samples per column so that ``samples`` fit in at most ``columns`` columns (at least 1)."""
    if columns < 1:
        raise ValueError(f"columns must be positive, got {columns}")
    return max(1, math.ceil(samples / columns))


def _extremes(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The minimum and maximum of a partial column, in time order (one point if they coincide)."""
    i, j = int(v.argmin()), int(v.argmax())
    picks = [i] if i == j else sorted((i, j))
    return t[picks], v[picks]


def decimate_run(t: np.ndarray, v: np.ndarray, first_index: int, per: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Decimate one contiguous run whose first sample has absolute index ``first_index``.

    Returns new arrays (never views of ``t``/``v``) with two points per full column and at
    most two for each partial column at either end. ``per == 1`` returns copies.
    """
    n = len(t)
    if n != len(v):
        raise ValueError(f"{n} times for {len(v)} values")
    if per <= 1 or n == 0:
        return t.copy(), v.copy()
    head = min(n, (-first_index) % per)  # samples before the first column boundary
    full = (n - head) // per
    end = head + full * per
    out_t: list[np.ndarray] = []
    out_v: list[np.ndarray] = []
    if head:
        pt, pv = _extremes(t[:head], v[:head])
        out_t.append(pt)
        out_v.append(pv)
    if full:
        tv = t[head:end].reshape(full, per)  # views: reshaping a contiguous slice copies nothing
        vv = v[head:end].reshape(full, per)
        lo = vv.argmin(axis=1)
        hi = vv.argmax(axis=1)
        rows = np.arange(full)
        first = np.minimum(lo, hi)
        second = np.maximum(lo, hi)
        ct = np.empty(2 * full)
        cv = np.empty(2 * full)
        ct[0::2] = tv[rows, first]
        ct[1::2] = tv[rows, second]
        cv[0::2] = vv[rows, first]
        cv[1::2] = vv[rows, second]
        out_t.append(ct)
        out_v.append(cv)
    if end < n:
        pt, pv = _extremes(t[end:], v[end:])
        out_t.append(pt)
        out_v.append(pv)
    return np.concatenate(out_t), np.concatenate(out_v)
