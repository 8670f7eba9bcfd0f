"""The Plots dock's measurements without a widget, on known data: the statistics read-out
with and without cursors, cursor places in a moving window, the trigger's capture window, XY
pairs, the CSV export and the numeric leaves of a dropped struct."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from workbench.acquire.acquisition import AcquisitionStats
from workbench.acquire.buffers import SampleStore
from workbench.plots import readout
from workbench.plots.plot_model import PlotsState, PlotState


@pytest.fixture
def known() -> tuple[SampleStore, PlotsState]:
    store = SampleStore()
    t = np.arange(0, 10, 0.01)
    for name, values in (("sine", np.sin(2 * np.pi * t)), ("ramp", t.copy())):
        store.add(name, 2000)
        store.append(name, t, values)
    state = PlotsState()
    for paths, xy in ((["sine", "ramp"], False), (["ramp", "sine"], True), (["ramp"], False)):
        plot = PlotState(xy=xy)
        state.add_curves(plot, paths)
        state.plots.append(plot)
    return store, state


def test_statistics_between_cursors_with_delta_y(known) -> None:
    store, state = known
    rows = readout.readout_rows(store, state, (2.0, 3.0), None, None)
    assert rows[0].startswith("A = 2.0000 s   B = 3.0000 s   Δt = 1.0000 s   (1/Δt = 1.000 Hz)")
    assert rows[1].split() == ["curve", "min", "max", "mean", "std", "rms", "Δy"]
    sine = next(r for r in rows if r.startswith("sine")).split()
    assert float(sine[1]) == -1 and float(sine[2]) == 1 and abs(float(sine[3])) < 0.01
    assert abs(float(sine[5]) - 2 ** -0.5) < 0.01  # rms of a full period
    ramps = [r for r in rows if r.startswith("ramp")]
    assert len(ramps) == 1  # in three plots, shown once
    assert ramps[0].split()[1:3] == ["2", "3"] and float(ramps[0].split()[6]) == 1.0
    # Between samples: Δy from the samples held at A and B (2.00 and 3.50).
    ramp = next(r for r in readout.readout_rows(store, state, (2.005, 3.505), None, None)
                if r.startswith("ramp")).split()
    assert float(ramp[6]) == 1.5
    same = readout.readout_rows(store, state, (4.0, 4.0), None, None)
    assert same[0] == "A = 4.0000 s   B = 4.0000 s   Δt = 0"


def test_statistics_over_a_window_and_scaled_curves(known) -> None:
    store, state = known
    state.plots[0].curves[1].scale, state.plots[0].curves[1].offset = 2.0, 1.0
    rows = readout.readout_rows(store, state, None, 1.0, 2.0)
    assert "Δy" not in rows[0]
    scaled = [r.split() for r in rows[1:] if r.startswith("ramp")]
    assert [float(r[1]) for r in scaled] == [3.0, 1.0]  # 2·1+1, and the plain ramp: 1
    assert readout.readout_rows(store, state, None, 20.0, 30.0) == rows[:1]  # no samples


def test_cursors_keep_their_place_in_a_moving_window() -> None:
    fractions = readout.cursor_fractions((12.5, 17.5), 10.0, 20.0)
    assert fractions == [0.25, 0.75]
    assert readout.cursor_times(fractions, 30.0, 50.0) == [35.0, 45.0]
    assert readout.cursor_fractions((0.0, 99.0), 10.0, 20.0) == [0.0, 1.0]  # clamped


def test_trigger_waits_for_the_window_after_the_edge(known) -> None:
    store, _state = known
    kwargs = {"span_s": 2.0, "level": 5.0, "edge": "rising", "pre": 0.25}
    capture = readout.trigger_capture(store, "ramp", 1.0, 10.0, **kwargs)
    assert capture is not None and abs(capture.hit - 5.0) < 0.011
    assert abs(capture.t0 - (capture.hit - 0.5)) < 1e-9
    assert abs(capture.t1 - capture.t0 - 2.0) < 1e-9
    assert readout.trigger_capture(store, "ramp", 1.0, 6.0, **kwargs) is None  # not yet in
    assert readout.trigger_capture(store, "ramp", 6.0, 10.0, **kwargs) is None  # armed after
    falling = readout.trigger_capture(store, "ramp", 1.0, 10.0,
                                      **{**kwargs, "edge": "falling"})
    assert falling is None  # a ramp never falls


def test_xy_points_pair_each_sample_with_the_x_held_then(known) -> None:
    store, state = known
    curve = state.plots[1].curves[0]
    x, y = readout.xy_points(store, "ramp", curve, 0.0, 1.0)
    assert np.allclose(x, np.arange(0, 1.001, 0.01)[: len(x)])
    assert np.allclose(y, np.sin(2 * np.pi * x))
    assert readout.xy_points(store, "ramp", curve, 20.0, 30.0) is None


def test_csv_export_of_the_plotted_channels(known, tmp_path) -> None:
    store, state = known
    assert readout.plotted_paths(state) == ["sine", "ramp"]
    path = tmp_path / "plot.csv"
    rows = readout.export_csv(path, store, state, (1.0, 2.0))
    with open(path, newline="") as source:
        table = list(csv.reader(source))
    assert table[0] == ["target_time_s", "sine", "ramp"]
    assert rows == len(table) - 1 == 101
    assert readout.export_csv(path, store, state) == 1000  # the whole history


def test_status_text_says_mode_rate_and_losses() -> None:
    stats = AcquisitionStats("stream", 3, 100.0, 98.76, 500, 2)
    assert readout.status_text(stats, False) == "stream: 3 variable(s), 98.8 of 100 Hz, 2 lost"
    idle = AcquisitionStats("poll", 1, None, None, 0, 0)
    assert readout.status_text(idle, True) == "poll: 1 variable(s), – Hz, 0 lost  (paused)"


def test_a_dropped_struct_becomes_its_numeric_leaves(native_file) -> None:
    from firmware_bridge.native import POSIX_EXECUTABLE
    from workbench.introspect.program import Program

    program = Program.load(str(native_file(POSIX_EXECUTABLE)))
    paths, errors = readout.leaf_paths(program, ["sched_stats", "fw_led_on", "fw_led_on",
                                                 "no_such_variable"])
    assert "sched_stats.cycle_counter" in paths and "sched_stats.overruns" in paths
    assert paths.count("fw_led_on") == 1 and len(errors) == 1
    assert "no_such_variable" in errors[0]
    capped, _ = readout.leaf_paths(program, ["sched_stats"], limit=2)
    assert len(capped) == 2
