"""Min/max decimation on the ring buffer's storage, and the value axis' hysteresis (no Qt)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.acquire.buffers import RingBuffer, SampleStore
from workbench.acquire.decimate import column_size, decimate_run
from workbench.plots.follow_range import follow_range


def test_columns_keep_every_extreme_in_time_order() -> None:
    t = np.arange(10_000, dtype=float)
    v = np.sin(t / 50.0)
    v[1234] = 7.0
    v[8765] = -3.0
    dt, dv = decimate_run(t, v, 0, column_size(len(t), 300))
    assert len(dt) <= 2 * 300 + 4
    assert dv.max() == 7.0 and dv.min() == -3.0
    assert np.all(np.diff(dt) >= 0)
    # Every point drawn is a real sample at its real time.
    assert np.array_equal(dv, v[dt.astype(int)])


def test_columns_are_aligned_to_the_absolute_index_so_a_scrolling_window_is_stable() -> None:
    rng = np.random.default_rng(7)
    t = np.arange(5000, dtype=float)
    v = rng.normal(size=5000)
    per = 16
    a_t, a_v = decimate_run(t[100:4100], v[100:4100], 100, per)
    b_t, b_v = decimate_run(t[137:4137], v[137:4137], 137, per)  # 37 samples later
    # The full columns both windows hold are the same points.
    lo, hi = 144, 4096  # first boundary at or after 137, last one at or before 4100
    a = (a_t >= lo) & (a_t < hi)
    b = (b_t >= lo) & (b_t < hi)
    assert np.array_equal(a_t[a], b_t[b]) and np.array_equal(a_v[a], b_v[b])


def test_a_nan_in_a_column_shows_as_nan() -> None:
    t = np.arange(100, dtype=float)
    v = np.zeros(100)
    v[42] = np.nan
    _, dv = decimate_run(t, v, 0, 10)
    assert np.isnan(dv).sum() == 2  # both points of that one column
    assert np.isfinite(dv).sum() == len(dv) - 2


def test_per_one_copies_and_bad_input_is_refused() -> None:
    t = np.arange(5.0)
    dt, dv = decimate_run(t, t * 2, 0, 1)
    assert np.array_equal(dt, t) and not np.shares_memory(dt, t)
    assert np.array_equal(dv, t * 2)
    with pytest.raises(ValueError):
        decimate_run(t, t[:3], 0, 2)
    with pytest.raises(ValueError):
        column_size(10, 0)


def test_ring_pieces_are_views_and_decimation_matches_the_copied_window() -> None:
    ring = RingBuffer(1000)
    t = np.arange(2600.0)
    v = np.cos(t / 9.0)
    for block in range(26):  # as records arrive: holds 1600..2599, wrapped at 2000
        ring.append(t[block * 100 : (block + 1) * 100], v[block * 100 : (block + 1) * 100])
    pieces = ring.pieces(1700.0, 2300.0)
    assert len(pieces) == 2  # across the wrap
    assert all(np.shares_memory(pt, ring.t) for pt, _, _ in pieces)  # no copy
    assert [first for _, _, first in pieces] == [1700, 2000]
    dt, dv = ring.decimated(1700.0, 2300.0, 50)
    full_t, full_v = ring.view(1700.0, 2300.0)
    assert dt[0] >= full_t[0] and dt[-1] <= full_t[-1]
    assert dv.min() == full_v.min() and dv.max() == full_v.max()
    assert len(dt) <= 2 * 50 + 8
    assert np.array_equal(dv, np.cos(dt / 9.0))


def test_store_decimates_under_its_lock_and_knows_no_missing_channel() -> None:
    store = SampleStore()
    store.add("x", 100)
    store.append("x", np.arange(50.0), np.arange(50.0))
    dt, dv = store.decimated("x", 10.0, 20.0, 100)
    assert dt.tolist() == list(range(10, 21)) and np.array_equal(dt, dv)
    assert store.decimated("gone", None, None, 10)[0].size == 0


def test_value_axis_follows_with_hysteresis() -> None:
    first = follow_range(None, -1.0, 1.0)
    assert first is not None and first[0] < -1.0 and first[1] > 1.0
    assert follow_range(first, -0.9, 0.95) is None  # still inside, still fills it: stays
    grown = follow_range(first, -1.0, 3.0)  # out of range: moves, with headroom
    assert grown is not None and grown[1] > 3.0
    assert follow_range(first, -0.1, 0.1) is not None  # fills too little of it: tightens
    flat = follow_range(None, 5.0, 5.0)  # a constant gets a visible band
    assert flat is not None and flat[0] < 5.0 < flat[1]
    with pytest.raises(ValueError):
        follow_range(None, 2.0, 1.0)


def test_value_held_at_a_time_across_the_wrap() -> None:
    store = SampleStore()
    store.add("x", 8)
    for block in range(3):  # holds 4..11, wrapped
        t = np.arange(block * 4, block * 4 + 4, dtype=float)
        store.append("x", t, t * 10)
    assert store.value_at("x", 7.5) == 70.0  # before the wrap
    assert store.value_at("x", 9.0) == 90.0  # after it, exactly on a sample
    assert store.value_at("x", 3.0) is None  # older than the history held
    assert store.value_at("gone", 5.0) is None
