"""Min/max pyramids draw a zoomed-out window as the samples would: every point drawn is a
sample, in time order, and each pixel column shows its samples' minimum and maximum.

Checked on random data (the hardest for an envelope) over windows of every size, at both
ends, sliding, and through the store the offline plots draw from.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.acquire.buffers import SampleStore
from workbench.acquire.decimate import decimate_run
from workbench.record.pyramid import ColumnStore, Pyramid
from workbench.record.reader import add_column

N = 200_000


@pytest.fixture(scope="module")
def column() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    return np.arange(N) / 1000.0, np.cumsum(rng.normal(size=N))


def check_envelope(t, v, out_t, out_v, lo, hi, columns) -> None:
    assert len(out_t) == len(out_v) and len(out_t) > 0
    assert np.all(np.diff(out_t) >= 0), "points out of time order"
    assert len(out_t) <= 2 * columns + 8
    index = np.searchsorted(t, out_t)
    np.testing.assert_array_equal(t[index], out_t)  # every point drawn is a sample
    np.testing.assert_array_equal(v[index], out_v)
    assert out_t[0] >= t[lo] and out_t[-1] <= t[hi - 1]
    # Each stretch between drawn points holds nothing beyond the extremes drawn around it.
    edges = np.searchsorted(out_t, t[lo:hi], "right")
    for k in np.unique(edges)[::max(1, len(np.unique(edges)) // 200)]:
        inside = v[lo:hi][edges == k]
        around = out_v[max(0, k - 2):k + 2]
        assert inside.min() >= around.min() - 1e-12 and inside.max() <= around.max() + 1e-12


@pytest.mark.parametrize("window", [(0.0, 200.0), (12.3456, 150.0), (0.0, 2.0),
                                    (199.0, 300.0), (50.0, 50.5), (None, None)])
@pytest.mark.parametrize("columns", [100, 1180])
def test_a_window_is_the_envelope_of_its_samples(column, window, columns) -> None:
    t, v = column
    out_t, out_v = Pyramid(t, v).decimated(*window, columns)
    lo = 0 if window[0] is None else int(np.searchsorted(t, window[0], "left"))
    hi = N if window[1] is None else int(np.searchsorted(t, window[1], "right"))
    check_envelope(t, v, out_t, out_v, lo, hi, columns)
    extremes = v[lo:hi]
    assert out_v.min() == extremes.min() and out_v.max() == extremes.max()


def test_a_short_window_is_reduced_from_the_samples_as_before(column) -> None:
    t, v = column
    lo, hi = int(np.searchsorted(t, 10.0)), int(np.searchsorted(t, 10.5, "right"))
    out = Pyramid(t, v).decimated(10.0, 10.5, 1180)
    expected = decimate_run(t[lo:hi], v[lo:hi], lo, 1)
    np.testing.assert_array_equal(out[0], expected[0])
    np.testing.assert_array_equal(out[1], expected[1])


def test_the_columns_stay_put_as_the_window_slides(column) -> None:
    t, v = column
    pyramid = Pyramid(t, v)
    a = pyramid.decimated(20.0, 120.0, 500)
    b = pyramid.decimated(20.4, 120.4, 500)
    shared = (a[0] > 21.0) & (a[0] < 119.0)
    both = np.isin(a[0][shared], b[0])
    assert both.all(), "a slid window drew other points where the two overlap"


def test_the_store_of_a_recording_draws_through_its_pyramids(column) -> None:
    t, v = column
    store = ColumnStore()
    add_column(store, "x", t, v)
    plain = SampleStore()
    add_column(plain, "x", t, v)
    out = store.decimated("x", None, None, 1000)
    assert store.pyramid("x") is not None and store.pyramid("x").levels
    check_envelope(t, v, *out, 0, N, 1000)
    assert out[1].min() == plain.decimated("x", None, None, 1000)[1].min()
    assert store.decimated("missing", None, None, 10)[0].size == 0


def _uncached(t, v, t0, t1, columns):
    return Pyramid(t, v).decimated(t0, t1, columns)  # a new pyramid: nothing remembered


@pytest.mark.parametrize("columns", [1300, 40])  # from the samples / from the levels
def test_a_sliding_window_reuses_its_columns_and_draws_the_same(column, columns) -> None:
    t, v = column
    pyramid = Pyramid(t, v)
    # Sliding both ways, overlapping by various amounts, jumping, zooming (another column
    # size), back again: every answer the same arrays as computed afresh.
    windows = [(10.0, 20.0), (14.9, 24.9), (15.0, 25.0), (12.3, 22.3), (24.0, 34.0),
               (100.0, 110.0), (100.0, 110.0), (50.0, 75.0), (52.0, 77.0), (10.0, 20.0),
               (0.0, 200.0), (-5.0, 3.0), (195.0, 205.0)]
    for t0, t1 in windows:
        out_t, out_v = pyramid.decimated(t0, t1, columns)
        want_t, want_v = _uncached(t, v, t0, t1, columns)
        np.testing.assert_array_equal(out_t, want_t)
        np.testing.assert_array_equal(out_v, want_v)


def test_a_window_moved_a_little_reduces_only_what_it_uncovered(column) -> None:
    t, v = column
    pyramid = Pyramid(t, v)
    pyramid.decimated(10.0, 20.0, 1300)  # 10,001 samples, 8 a column
    assert pyramid.samples.reduced >= 10_000
    pyramid.decimated(10.5, 20.5, 1300)
    assert pyramid.samples.reduced <= 500 + 2 * 8  # the 0.5 s uncovered and the two ends
    a_t, a_v = pyramid.decimated(10.5, 20.5, 1300)
    assert pyramid.samples.reduced <= 2 * 8  # nothing new: only the partial end columns
    b_t, b_v = decimate_run(t[10_500:20_501], v[10_500:20_501], 10_500, 8)
    np.testing.assert_array_equal(a_t, b_t)
    np.testing.assert_array_equal(a_v, b_v)


def test_remembered_columns_are_not_changed_by_a_caller(column) -> None:
    t, v = column
    pyramid = Pyramid(t, v)
    for t0, t1 in ((8.0, 15.999), (10.0, 20.0)):  # whole columns only; partial ones at the ends
        _t, out_v = pyramid.decimated(t0, t1, 1000)
        want = out_v.copy()
        out_v[:] = 0.0  # a caller scaling in place must not spoil the next frame
        _t, again_v = pyramid.decimated(t0, t1, 1000)
        np.testing.assert_array_equal(again_v, want)
