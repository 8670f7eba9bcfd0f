"""What the plots compute from samples: statistics, cursor read-outs, triggers, CSV tables.

All functions take plain numpy arrays of target time and value, so they are tested on known
data without a window: ``statistics`` over a time window (min, max, mean, standard deviation,
RMS), ``value_at`` for a cursor (the last sample at or before the cursor, as an oscilloscope
holds it), ``find_trigger`` for a level crossing on a rising or falling edge, and
``write_csv`` for one row per sample time with one column per channel (empty where a channel
has no sample at that time).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np


@dataclass(frozen=True)
class Statistics:
    count: int
    minimum: float
    maximum: float
    mean: float
    std: float
    rms: float


def window(t: np.ndarray, v: np.ndarray, t0: float | None, t1: float | None
           ) -> tuple[np.ndarray, np.ndarray]:
    lo = 0 if t0 is None else int(np.searchsorted(t, t0, "left"))
    hi = len(t) if t1 is None else int(np.searchsorted(t, t1, "right"))
    return t[lo:hi], v[lo:hi]


def statistics(t: np.ndarray, v: np.ndarray, t0: float | None = None,
               t1: float | None = None) -> Statistics | None:
    """Statistics of the samples with ``t0 <= t <= t1``; ``None`` when there are none."""
    if t0 is not None and t1 is not None and t1 < t0:
        t0, t1 = t1, t0
    _, w = window(t, v, t0, t1)
    if len(w) == 0:
        return None
    return Statistics(len(w), float(w.min()), float(w.max()), float(w.mean()),
                      float(w.std()), float(math.sqrt(float(np.mean(w * w)))))


def value_at(t: np.ndarray, v: np.ndarray, at: float) -> float | None:
    """The value held at time ``at``: the last sample not after it."""
    i = int(np.searchsorted(t, at, "right")) - 1
    return None if i < 0 else float(v[i])


def find_trigger(t: np.ndarray, v: np.ndarray, level: float, edge: str = "rising",
                 after: float | None = None) -> float | None:
    """Time of the first sample (after ``after``) that crosses ``level`` on ``edge``."""
    if edge not in ("rising", "falling", "either"):
        raise ValueError(f"edge must be rising, falling or either, not {edge!r}")
    if len(v) < 2:
        return None
    start = 0 if after is None else max(0, int(np.searchsorted(t, after, "right")) - 1)
    prev, cur = v[start:-1], v[start + 1 :]
    rising = (prev < level) & (cur >= level)
    falling = (prev > level) & (cur <= level)
    hits = rising if edge == "rising" else falling if edge == "falling" else rising | falling
    idx = np.flatnonzero(hits)
    return None if len(idx) == 0 else float(t[start + 1 + idx[0]])


def merge_columns(channels: Mapping[str, tuple[np.ndarray, np.ndarray]]
                  ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """One time axis (the union of all sample times) and each channel on it (NaN = none)."""
    if not channels:
        return np.empty(0), {}
    times = np.unique(np.concatenate([t for t, _ in channels.values()]))
    columns = {}
    for name, (t, v) in channels.items():
        column = np.full(len(times), np.nan)
        column[np.searchsorted(times, t)] = v
        columns[name] = column
    return times, columns


def write_csv(out: TextIO | str | Path, channels: Mapping[str, tuple[np.ndarray, np.ndarray]],
              time_name: str = "target_time_s") -> int:
    """Write the merged table; returns the number of data rows."""
    if isinstance(out, str | Path):
        with open(out, "w", newline="", encoding="utf-8") as handle:
            return write_csv(handle, channels, time_name)
    times, columns = merge_columns(channels)
    writer = csv.writer(out)
    names = list(columns)
    writer.writerow([time_name, *names])
    for i, stamp in enumerate(times):
        row = [f"{stamp:.6f}"]
        for name in names:
            value = columns[name][i]
            row.append("" if math.isnan(value) else repr(float(value)))
        writer.writerow(row)
    return len(times)
