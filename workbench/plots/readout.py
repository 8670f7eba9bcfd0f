"""What the Plots dock measures on the sample store, without a widget: the statistics read-out
(between the A/B cursors or over a window), where cursors ride in a moving window, the
trigger's capture window, XY pairs, the CSV export of the plotted channels, the status line,
and the numeric leaves a dropped struct or array becomes.

Each function takes the ``SampleStore`` and the ``PlotsState`` (or plain numbers) and returns
text, numbers or arrays, so the dock only draws what they give and they are tested on known
data (tests/plots/test_plot_readout.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.acquire.acquisition import AcquisitionStats
from workbench.acquire.buffers import SampleStore
from workbench.introspect.leaf_values import is_leaf
from workbench.introspect.program import IntrospectError, Program

from .analysis import Statistics, find_trigger, statistics, write_csv
from .plot_model import CurveState, PlotsState

CURVE_WIDTH = 32  # characters of a curve's path in the read-out (its end: the leaf)
MAX_LEAVES = 64  # of one dropped struct or array

# A curve's statistics over [t0, t1] as shown (scale, offset applied): the default copies the
# window from the store; a recording offline answers from block summaries instead.
StatisticsOf = Callable[[str, float | None, float | None, float, float], Statistics | None]


def leaf_paths(program: Program, paths: list[str], limit: int = MAX_LEAVES
               ) -> tuple[list[str], list[str]]:
    """``paths`` with structs and arrays replaced by their numeric leaves (at most ``limit``
    of each), each once; and the errors of the paths that do not resolve."""
    result: list[str] = []
    errors: list[str] = []
    for path in paths:
        try:
            node = program.resolve(path)
        except IntrospectError as exc:
            errors.append(str(exc))
            continue
        leaves = [node] if is_leaf(node) else list(program.leaves(node))[:limit]
        result.extend(n.path for n in leaves if n.path not in result)
    return result, errors


def status_text(stats: AcquisitionStats, paused: bool) -> str:
    """The dock's status line: how, how many, how fast, how many lost."""
    rate = f"{stats.achieved_hz:.1f}" if stats.achieved_hz else "–"
    expected = f" of {stats.expected_hz:.0f}" if stats.expected_hz else ""
    return (f"{stats.mode}: {stats.channels} variable(s), {rate}{expected} Hz, "
            f"{stats.lost} lost{'  (paused)' if paused else ''}")


def readout_rows(store: SampleStore, state: PlotsState, cursors: tuple[float, float] | None,
                 t0: float | None, t1: float | None) -> list[str]:
    """Statistics of every curve: between the cursors when given, else over [t0, t1]; with
    cursors, a first row of A, B, Δt and 1/Δt and a Δy column."""
    return [text for _path, text in readout_table(store, state, cursors, t0, t1)]


def readout_table(store: SampleStore, state: PlotsState, cursors: tuple[float, float] | None,
                  t0: float | None, t1: float | None,
                  statistics_of: StatisticsOf | None = None) -> list[tuple[str | None, str]]:
    """``readout_rows`` with the path of each row's curve (``None`` for the heading rows):
    the rows name a long path by its end only, the right-click menu needs all of it.
    ``statistics_of`` replaces the statistics of the copied window (see ``StatisticsOf``)."""
    rows: list[tuple[str | None, str]] = []
    if cursors is not None:
        a, b = cursors
        rows.append((None, f"A = {a:.4f} s   B = {b:.4f} s   Δt = {b - a:.4f} s"
                     f"   (1/Δt = {1 / (b - a):.3f} Hz)" if b != a else
                     f"A = {a:.4f} s   B = {b:.4f} s   Δt = 0"))
        t0, t1 = min(a, b), max(a, b)
    rows.append((None, f"{'curve':{CURVE_WIDTH}} {'min':>10} {'max':>10} {'mean':>10} "
                 f"{'std':>10} {'rms':>10}" + (f" {'Δy':>10}" if cursors else "")))
    shown: set[tuple[str, float, float]] = set()
    for plot in state.plots:
        for curve in plot.curves:
            key = (curve.path, curve.scale, curve.offset)
            if key in shown:
                continue  # the same variable in two plots: the same figures, once
            shown.add(key)
            row = _curve_row(store, curve, cursors, t0, t1, statistics_of)
            if row is not None:
                rows.append((curve.path, row))
    return rows


def _curve_row(store: SampleStore, curve: CurveState, cursors: tuple[float, float] | None,
               t0: float | None, t1: float | None,
               statistics_of: StatisticsOf | None = None) -> str | None:
    if statistics_of is not None:
        s = statistics_of(curve.path, t0, t1, curve.scale, curve.offset)
    else:
        # Only the window is copied: statistics never scan a long history.
        t, v = store.view(curve.path, t0, t1)
        s = statistics(t, v * curve.scale + curve.offset)
    if s is None:
        return None
    row = (f"{curve.path[-CURVE_WIDTH:]:{CURVE_WIDTH}} {s.minimum:10.4g} {s.maximum:10.4g} "
           f"{s.mean:10.4g} {s.std:10.4g} {s.rms:10.4g}")
    if cursors is not None:
        # Looked up in the store: the sample held at A may be before the window.
        ya, yb = (store.value_at(curve.path, c) for c in cursors)
        if ya is not None and yb is not None:
            row += f" {(yb - ya) * curve.scale:10.4g}"
    return row


def cursor_fractions(positions: tuple[float, float], t0: float, t1: float) -> list[float]:
    """Where in the window [t0, t1] the cursors are (0 its start, 1 its end, clamped), so
    that they keep their place on screen when the window moves on."""
    return [min(1.0, max(0.0, (p - t0) / (t1 - t0))) for p in positions]


def cursor_times(fractions: list[float], t0: float, t1: float) -> list[float]:
    """The cursors' times in the window [t0, t1] at ``fractions`` of it."""
    return [t0 + fraction * (t1 - t0) for fraction in fractions]


@dataclass(frozen=True)
class Capture:
    """A trigger that fired: the crossing and the window to show around it."""

    hit: float
    t0: float
    t1: float


def trigger_capture(store: SampleStore, path: str, armed_at: float, t_end: float, *,
                    span_s: float, level: float, edge: str, pre: float) -> Capture | None:
    """The capture window of the first ``edge`` crossing of ``level`` on ``path`` after
    ``armed_at``, with ``pre`` (a fraction of ``span_s``) of history before it; ``None``
    until there is one and the samples after it fill the rest of the window."""
    t, v = store.view(path, armed_at - span_s, t_end)
    hit = find_trigger(t, v, level, edge, after=armed_at)
    if hit is None:
        return None
    before = pre * span_s
    if t_end < hit + span_s - before:
        return None  # wait until the post-trigger part of the window is in
    return Capture(hit, hit - before, hit - before + span_s)


def xy_points(store: SampleStore, x_path: str, curve: CurveState, t0: float,
              t1: float) -> tuple[np.ndarray, np.ndarray] | None:
    """One curve of an XY plot over [t0, t1]: each of its samples against the X variable's
    value held at that time (samples before X's first are dropped); ``None`` while X has no
    sample in the window."""
    xt, xv = store.view(x_path, t0, t1)
    if len(xt) == 0:
        return None
    yt, yv = store.view(curve.path, t0, t1)
    idx = np.searchsorted(xt, yt, "right") - 1
    keep = idx >= 0
    return xv[idx[keep]], yv[keep] * curve.scale + curve.offset


def plotted_paths(state: PlotsState) -> list[str]:
    """Every path the plots show, once, in plot order."""
    return list(dict.fromkeys(p for plot in state.plots for p in plot.paths()))


def export_csv(path: str | Path, store: SampleStore, state: PlotsState,
               window: tuple[float, float] | None = None) -> int:
    """Write the plotted channels (over ``window``, else their whole history) as CSV;
    returns the number of rows."""
    t0, t1 = window if window is not None else (None, None)
    return write_csv(path, {p: store.view(p, t0, t1) for p in plotted_paths(state)})
