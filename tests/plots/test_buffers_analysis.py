"""Ring buffers, peak downsampling, statistics, cursors, triggers and CSV on known data."""

from __future__ import annotations

import io
import math
import threading

import numpy as np
import pytest

from workbench.acquire.buffers import RingBuffer, SampleStore, peak_downsample
from workbench.plots.analysis import find_trigger, statistics, value_at, write_csv


def test_ring_wraps_and_keeps_the_newest_in_order() -> None:
    ring = RingBuffer(5)
    ring.append(np.arange(3.0), np.arange(3.0) * 10)
    ring.append(np.arange(3.0, 7.0), np.arange(3.0, 7.0) * 10)
    t, v = ring.view()
    assert t.tolist() == [2, 3, 4, 5, 6]
    assert v.tolist() == [20, 30, 40, 50, 60]
    ring.append(np.arange(10.0, 20.0), np.arange(10.0, 20.0))  # more than the capacity
    assert ring.view()[0].tolist() == [15, 16, 17, 18, 19]
    assert ring.total == 17


def test_view_clips_to_the_window_across_the_wrap() -> None:
    ring = RingBuffer(8)
    ring.append(np.arange(12.0), np.arange(12.0))  # holds 4..11, wrapped
    t, _ = ring.view(5.5, 9.0)
    assert t.tolist() == [6, 7, 8, 9]
    assert ring.view(100, 200)[0].size == 0


def test_store_is_bounded_and_safe_across_threads() -> None:
    store = SampleStore()
    store.add("x", 1000)
    before = store.nbytes()

    def writer() -> None:
        for block in range(200):
            t = np.arange(block * 50, block * 50 + 50, dtype=float)
            store.append("x", t, t)

    thread = threading.Thread(target=writer)
    thread.start()
    while thread.is_alive():
        t, v = store.view("x")
        assert np.all(np.diff(t) > 0)  # never a torn, half-written view
        assert np.array_equal(t, v)
    thread.join()
    assert store.count("x") == 1000 and store.total("x") == 10_000
    assert store.nbytes() == before
    assert not store.append("gone", np.zeros(1), np.zeros(1))


def test_peak_downsampling_keeps_every_spike() -> None:
    t = np.arange(100_000, dtype=float)
    v = np.zeros_like(t)
    v[12_345] = 9.0
    v[77_777] = -4.0
    dt, dv = peak_downsample(t, v, 500)
    assert len(dt) <= 2 * 500 + 2
    assert dv.max() == 9.0 and dv.min() == -4.0
    assert np.all(np.diff(dt) >= 0)
    assert dt[-1] <= t[-1]


def test_statistics_on_known_data() -> None:
    t = np.arange(10.0)
    v = np.array([1.0, -1.0] * 5)
    s = statistics(t, v)
    assert (s.count, s.minimum, s.maximum, s.mean, s.std, s.rms) == (10, -1, 1, 0, 1, 1)
    s = statistics(t, np.arange(10.0), 2.0, 5.0)  # values 2, 3, 4, 5
    assert s.count == 4 and s.mean == 3.5
    assert s.std == pytest.approx(math.sqrt(1.25))
    assert s.rms == pytest.approx(math.sqrt((4 + 9 + 16 + 25) / 4))
    assert statistics(t, v, 5.0, 2.0) == statistics(t, v, 2.0, 5.0)  # B before A
    assert statistics(t, v, 20.0, 30.0) is None


def test_cursor_value_is_the_last_sample_not_after_it() -> None:
    t = np.array([0.0, 0.01, 0.02])
    v = np.array([5.0, 6.0, 7.0])
    assert value_at(t, v, 0.015) == 6.0
    assert value_at(t, v, 0.02) == 7.0
    assert value_at(t, v, -1.0) is None


def test_trigger_edges() -> None:
    t = np.arange(8.0)
    v = np.array([0, 0, 2, 3, 1, 0, 2, 0], dtype=float)
    assert find_trigger(t, v, 1.5, "rising") == 2.0
    assert find_trigger(t, v, 1.5, "rising", after=2.0) == 6.0
    assert find_trigger(t, v, 1.5, "falling") == 4.0
    assert find_trigger(t, v, 5.0, "either") is None
    with pytest.raises(ValueError):
        find_trigger(t, v, 1.0, "sideways")


def test_csv_has_one_row_per_sample_time_and_empty_cells_for_missing() -> None:
    out = io.StringIO()
    rows = write_csv(out, {
        "a": (np.array([0.01, 0.02, 0.03]), np.array([1.0, 2.0, 3.0])),
        "b.c": (np.array([0.02]), np.array([-0.5])),
    })
    assert rows == 3
    assert out.getvalue().splitlines() == [
        "target_time_s,a,b.c",
        "0.010000,1.0,",
        "0.020000,2.0,-0.5",
        "0.030000,3.0,",
    ]
