"""Block statistics of a recorded column equal the statistics of the samples themselves.

``BlockStats`` answers any window from per-block summaries plus the partial blocks at its
ends; each case here is checked against ``analysis.statistics`` on the very samples: windows
inside one block, across many, at the ends, beyond the data, empty, reversed; a large offset
(where raw sums of squares would cancel the variance away); a NaN; scale and offset.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.acquire.buffers import SampleStore
from workbench.plots.analysis import statistics
from workbench.record.block_stats import BlockStats, ColumnStats
from workbench.record.reader import add_column


def same(a, b) -> None:
    assert a is not None and b is not None
    assert a.count == b.count
    np.testing.assert_allclose([a.minimum, a.maximum, a.mean, a.std, a.rms],
                               [b.minimum, b.maximum, b.mean, b.std, b.rms], rtol=1e-9,
                               atol=1e-12)


@pytest.mark.parametrize("offset", [0.0, 1e6])
@pytest.mark.parametrize("window", [(None, None), (0.0, 599.999), (1.2345, 500.1),
                                    (3.0, 3.5), (10.0, 10.001), (-5.0, 2.5), (599.0, 700.0),
                                    (1.024, 4.096), (4.0, 2.0)])
def test_a_window_has_the_statistics_of_its_samples(offset: float, window) -> None:
    rng = np.random.default_rng(7)
    t = np.arange(600_000) / 1000.0
    v = offset + np.sin(t) + rng.normal(scale=0.1, size=len(t))
    stats = BlockStats(t, v)
    same(stats.window(*window), statistics(t, v, *window))


def test_an_empty_window_and_a_short_column() -> None:
    t = np.arange(10) / 10.0
    v = np.arange(10.0)
    stats = BlockStats(t, v)
    assert stats.window(5.0, 6.0) is None
    same(stats.window(0.25, 0.75), statistics(t, v, 0.25, 0.75))
    assert BlockStats(np.empty(0), np.empty(0)).window(None, None) is None


def test_a_nan_in_the_window_makes_every_figure_nan_as_on_the_samples() -> None:
    t = np.arange(50_000) / 1000.0
    v = np.cos(t)
    v[20_000] = np.nan
    s = BlockStats(t, v).window(1.0, 40.0)
    assert s is not None and all(math.isnan(x) for x in
                                 (s.minimum, s.maximum, s.mean, s.std, s.rms))
    same(BlockStats(t, v).window(21.0, 40.0), statistics(t, v, 21.0, 40.0))


def test_a_stores_channels_scaled_as_the_curves_show_them() -> None:
    store = SampleStore()
    t = np.arange(30_000) / 1000.0
    v = np.sin(3 * t)
    add_column(store, "a", t, v)
    stats = ColumnStats(store)
    same(stats.statistics("a", 2.0, 25.0, -2.0, 1.5), statistics(t, v * -2.0 + 1.5, 2.0, 25.0))
    assert stats.statistics("missing", None, None) is None
    assert stats.column("a").t is t  # the recording's own arrays, no copy
