"""Recording benchmark: a 10-minute, 32-channel, 1 kHz recording written, opened, scrubbed.

*Write*: ``RecordingWriter`` takes 32 channels at 1 kHz in blocks of 10 ms (as stream records
arrive) as fast as it can, one MCAP message per sample plus its columnar cache; printed as
messages per second against the 32,000 a second the live rate needs. *Open*: from
``open_recording`` to the offline window's four plots of eight curves all drawn, through the
cache (``run.mcap.columns.npz``); the baseline, in the same run, is ``numpy.load`` of the same
samples from one plain ``.npy`` file, and the raw read of the MCAP file's bytes is printed too.
*Cold open*: the same through the MCAP file alone (no cache), on a shorter recording written
the same way (the full one would take minutes: that is why the cache exists), as messages per
second. *Scrub*: frames per second while the 10 s window sweeps the recording (each frame:
the window moved, cursor A on its middle, every plot decimated and repainted, the values and
log at the cursor updated), and while only the cursor moves with the whole recording in view;
each with the GUI thread's CPU time per frame (``time.thread_time``), which on a shared
machine is what tells whether an idle core reaches the goal (33 ms per frame for 30 frames/s);
the baseline is the live plot panel's own frame over the same curves and the same moving
window (what its timer draws when samples come in), in the same run. *Zoomed out*: a 120 s
window sweeping, through the recording's min/max pyramids and through a plain store of the
same arrays (every sample of the window reduced each frame). ``--compare``: each sweep is
measured also with the scrubbing's own economies switched off (``economies_off``: the
columns a sliding window shares with the last frame reduced again, the ticks of each of the
stacked time axes worked out by itself, the cursor labels and legend rows drawn afresh
each frame, the dirty region of a frame that redrew every curve worked out item by item),
in alternating blocks of frames in the same run, so that the load of other jobs falls on
both alike; printed as the ratio of the two. ``--keep FILE``
writes the recording once and reuses it (writing it takes minutes); ``--no-cold`` leaves
out the cold open.

    QT_QPA_PLATFORM=offscreen PYTHONPATH=. .venv/bin/python bench/recording.py [--minutes 10]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np
from PySide6.QtCore import QEvent, QObject
from PySide6.QtWidgets import QApplication, QMainWindow

from workbench.acquire.buffers import SampleStore
from workbench.gui.plots import plot_view
from workbench.gui.plots.plot_panel import PlotPanel
from workbench.gui.recording import RecordingWindow
from workbench.gui.recording.offline_plots import OfflinePlots
from workbench.gui.recording.offline_view import OfflineView
from workbench.record import RecordingWriter, Variable, open_recording, pyramid
from workbench.record.columns import cache_path
from workbench.record.reader import add_column

CHANNELS = 32
RATE_HZ = 1000
BLOCK = 10  # samples per stream record
OPEN_GOAL_S = 2.0
SCRUB_GOAL_FPS = 30.0
SPAN_S = 10.0
WIDE_S = 120.0


def write(path: Path, seconds: float) -> tuple[float, int]:
    """Write the recording; (seconds it took, messages)."""
    names = [f"robot.ch{i:02d}" for i in range(CHANNELS)]
    writer = RecordingWriter(path, metadata={"workbench.recording": {"url": "bench"}})
    writer.add_variables([Variable(n, "float") for n in names])
    writer.event("segment", 0.0, segment=0)
    freq = 0.5 + 0.1 * np.arange(CHANNELS)[:, None]
    started = time.perf_counter()
    blocks = round(seconds * RATE_HZ / BLOCK)
    for b in range(blocks):
        t = (b * BLOCK + np.arange(BLOCK)) / RATE_HZ
        values = np.sin(2 * np.pi * freq * t) + 0.01 * np.arange(CHANNELS)[:, None]
        for i, name in enumerate(names):
            writer.samples(name, t, values[i])
        if b % 100 == 99:
            writer.sync(60)  # back-pressure: never more than a second of data queued
        if b % 3000 == 2999:
            writer.command("push", float(t[-1]), args={"strength_ns": 8.0})
            writer.log(1, f"block {b + 1}", float(t[-1]), None)
    stats = writer.close()
    assert stats.dropped == 0, f"{stats.dropped} samples dropped"
    return time.perf_counter() - started, stats.messages


def settle(app: QApplication) -> None:
    for _ in range(3):
        app.processEvents()


def all_drawn(window: RecordingWindow) -> bool:
    for view in window.plots.views:
        for item in view.items.values():
            x, _ = item.getData()
            if x is None or not len(x):
                return False
    return True


def open_window(app: QApplication, path: Path) -> tuple[float, RecordingWindow]:
    started = time.perf_counter()
    recording = open_recording(path)
    window = RecordingWindow(recording, paths=[])
    window.resize(1600, 1000)
    window.show()
    names = list(recording.variables)
    for k in range(4):
        window.plots.add_plot(names[8 * k: 8 * k + 8])
    window.plots.show_all()
    while not all_drawn(window):
        app.processEvents()
    for view in window.plots.views:
        view.viewport().repaint()
    return time.perf_counter() - started, window


def baseline_npy(path: Path, recording_path: Path) -> float:
    """``numpy.load`` of the same samples (one time array and 32 value arrays) from .npy."""
    rec = open_recording(recording_path)
    columns = list(rec.segments[0].values())
    np.save(path, np.stack([columns[0].t, *[c.v for c in columns]]), allow_pickle=False)
    del rec, columns
    started = time.perf_counter()
    np.load(path, allow_pickle=False)
    return time.perf_counter() - started


def raw_read(path: Path) -> float:
    started = time.perf_counter()
    with open(path, "rb") as handle:
        while handle.read(1 << 24):
            pass
    return time.perf_counter() - started


class Paints(QObject):
    """Counts the paint events of the plots' viewports: a frame is one that painted them."""

    def __init__(self, window: RecordingWindow) -> None:
        super().__init__()
        self.count = 0
        for view in window.plots.views:
            view.viewport().installEventFilter(self)

    def eventFilter(self, _watched: QObject, event: QEvent) -> bool:
        if event.type() == QEvent.Type.Paint:
            self.count += 1
        return False


@dataclass(frozen=True)
class Frames:
    """What ``count`` frames took: wall time, and the GUI thread's CPU time (``thread_time``:
    on a shared machine the wall rate measures the other jobs too; the CPU time per frame
    says what rate an idle core would give, 1 / cpu_ms)."""

    count: int
    wall_s: float
    cpu_s: float

    @property
    def fps(self) -> float:
        return self.count / self.wall_s

    @property
    def cpu_ms(self) -> float:
        return 1000 * self.cpu_s / self.count

    def text(self) -> str:
        return (f"{self.fps:.0f} frames/s, GUI thread {self.cpu_ms:.1f} ms CPU per frame "
                f"(= {1000 / self.cpu_ms:.0f} frames/s on an idle core)")


def frames(app: QApplication, window: RecordingWindow, step: Callable[[int], None],
           count: int) -> Frames:
    """``count`` frames: ``step(k)``, the panel's refresh, and the event processing that
    paints every plot (checked: each frame painted all of them)."""
    paints = Paints(window)
    plots = len(window.plots.views)
    started, cpu = time.perf_counter(), time.thread_time()
    for k in range(count):
        before = paints.count
        step(k)
        if isinstance(window.plots, OfflinePlots):
            window.plots.refresh()
        app.processEvents()
        assert paints.count - before >= plots, "a frame did not paint every plot"
    return Frames(count, time.perf_counter() - started, time.thread_time() - cpu)


@contextlib.contextmanager
def economies_off(window: RecordingWindow) -> Iterator[None]:
    """The scrubbing as it was without its economies (for ``--compare``): every frame's
    columns reduced afresh, each time axis's ticks worked out by itself, the cursor labels'
    transforms worked out and their text drawn anew whenever a line moved, the legend's rows
    drawn anew at every frame (pyqtgraph's own behaviour), the dirty region of a frame that
    redrew every curve worked out from every item's bounds."""
    from PySide6.QtWidgets import QGraphicsItem

    labels = [line.label for view in window.plots.views for line in view.cursors]
    legend = [item for view in window.plots.views for row in view.legend.items
              for item in (row[0], row[1].item)]
    run, update = pyramid._Columns.run, plot_view.CursorLabel.updateTransform
    ticks = plot_view.SharedTicksAxis.tickValues
    full = OfflineView.expect_full_repaint
    OfflineView.expect_full_repaint = lambda self: None  # type: ignore[method-assign]
    plot_view.SharedTicksAxis.tickValues = plot_view.pg.AxisItem.tickValues  # type: ignore
    pyramid._Columns.run = (  # type: ignore[method-assign]
        lambda self, lo, hi, per: pyramid.decimate_run(self.t[lo:hi], self.v[lo:hi], lo, per))
    plot_view.CursorLabel.updateTransform = (  # type: ignore[method-assign]
        plot_view.pg.InfLineLabel.updateTransform)
    for label in labels:
        label.textItem.setCacheMode(QGraphicsItem.CacheMode.NoCache)
    for item in legend:
        item.setCacheMode(QGraphicsItem.CacheMode.NoCache)
    try:
        yield
    finally:
        pyramid._Columns.run = run  # type: ignore[method-assign]
        plot_view.CursorLabel.updateTransform = update  # type: ignore[method-assign]
        plot_view.SharedTicksAxis.tickValues = ticks  # type: ignore[method-assign]
        OfflineView.expect_full_repaint = full  # type: ignore[method-assign]
        for item in [label.textItem for label in labels] + legend:
            item.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)


def compared(app: QApplication, window: RecordingWindow, step: Callable[[int], None],
             count: int, blocks: int = 4) -> tuple[Frames, Frames]:
    """``count`` frames of ``step`` with the economies and ``count`` without them, in
    alternating blocks (the frames walk the same path both ways)."""
    size = count // blocks
    on, off = Frames(0, 0.0, 0.0), Frames(0, 0.0, 0.0)
    for b in range(blocks):
        def part(k: int, b: int = b) -> None:
            step(b * size + k)
        with economies_off(window):
            f = frames(app, window, part, size)
        off = Frames(off.count + f.count, off.wall_s + f.wall_s, off.cpu_s + f.cpu_s)
        f = frames(app, window, part, size)
        on = Frames(on.count + f.count, on.wall_s + f.wall_s, on.cpu_s + f.cpu_s)
    return on, off


def load() -> str:
    return open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"


def live_frames(app: QApplication, window: RecordingWindow, stride: float, count: int
                ) -> Frames:
    """The baseline: the live ``PlotPanel`` drawing the same curves as its timer does when
    new samples came in (its window moved by ``stride``), in a window of the same size."""
    panel = PlotPanel(None)
    for key in window.plots.store.keys():  # noqa: SIM118 - a SampleStore, not a dict
        add_column(panel.store, str(key), *window.plots.store.view(key))
    host = QMainWindow()
    host.setCentralWidget(panel)
    host.resize(window.plots.size())
    host.show()
    for view in window.plots.views:
        panel.add_plot([c.path for c in view.state.curves])
    settle(app)
    start = window.plots.span()[0]

    class Live:  # what the frames' checker counts: this panel's plots
        plots = panel

    def step(k: int) -> None:
        a = start + k * stride
        panel._draw(a, a + SPAN_S)
        panel.views[0].setXRange(a, a + SPAN_S, padding=0)
        panel._settle_transforms()

    measured = frames(app, Live, step, count)  # type: ignore[arg-type]
    panel.shutdown()
    host.close()
    return measured


def report_write(out: Path, minutes: float, took: float, messages: int) -> None:
    rate = messages / took
    live = rate / (CHANNELS * RATE_HZ)
    print(f"write: {minutes:g} min x {CHANNELS} ch x {RATE_HZ} Hz = {messages:,} "
          f"messages in {took:.1f} s: {rate:,.0f} messages/s = x{live:.2f} the live rate; "
          f"{out.stat().st_size / 1e6:.0f} MB MCAP + "
          f"{cache_path(out).stat().st_size / 1e6:.0f} MB cache")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--cold-seconds", type=float, default=20.0,
                        help="length of the recording opened without a cache")
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--compare", action="store_true",
                        help="measure each sweep also without the scrubbing's economies")
    parser.add_argument("--no-cold", action="store_true", help="leave out the cold open")
    parser.add_argument("--dir", help="where to write (default: a temporary directory)")
    parser.add_argument("--keep", metavar="FILE",
                        help="write the recording to FILE and keep it; if FILE is there "
                             "already, open it instead of writing another")
    args = parser.parse_args()
    app = QApplication.instance() or QApplication([])
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        out = Path(args.keep) if args.keep else Path(tmp) / "bench.mcap"
        seconds = args.minutes * 60
        if out.is_file():
            messages = open_recording(out).messages
            print(f"write: not measured, {out} ({messages:,} messages) reused")
        else:
            took, messages = write(out, seconds)
            report_write(out, args.minutes, took, messages)

        raw = raw_read(out)
        npy = baseline_npy(Path(tmp) / "baseline.npy", out)
        opened, window = open_window(app, out)
        print(f"open (cache) to 4 plots x 8 curves drawn: {opened:.2f} s (goal {OPEN_GOAL_S:g} s)"
              f"; baseline numpy.load of the same samples: {npy:.2f} s -> x{opened / npy:.1f};"
              f" raw read of the MCAP file: {raw:.2f} s")

        t0, t1 = window.plots.span()
        window.plots.show_range(t0, t0 + SPAN_S)
        settle(app)
        stride = (t1 - t0 - SPAN_S) / args.frames
        live = live_frames(app, window, stride, args.frames)

        def sweep(k: int) -> None:
            a = t0 + k * stride
            window.plots.show_range(a, a + SPAN_S)
            window.plots.set_cursor_positions(a + SPAN_S / 2, a + SPAN_S * 0.75)

        if args.compare:
            sweeping, sweeping_off = compared(app, window, sweep, args.frames)
        else:
            sweeping = frames(app, window, sweep, args.frames)
        window.plots.show_all()
        settle(app)

        def cursor(k: int) -> None:
            a = t0 + (k + 0.5) * (t1 - t0) / args.frames
            window.plots.set_cursor_positions(a, t1)

        cursoring = frames(app, window, cursor, args.frames)

        # Zoomed out: a 120 s window sweeping, through the pyramids and, as the baseline,
        # through a plain store of the same arrays (every sample of the window reduced).
        wide_stride = (t1 - t0 - WIDE_S) / args.frames

        def wide(k: int) -> None:
            a = t0 + k * wide_stride
            window.plots.show_range(a, a + WIDE_S)
            window.plots.set_cursor_positions(a + WIDE_S / 2, a + WIDE_S * 0.75)

        window.plots.show_range(t0, t0 + WIDE_S)
        settle(app)
        if args.compare:
            pyramids, pyramids_off = compared(app, window, wide, args.frames)
        else:
            pyramids = frames(app, window, wide, args.frames)
        plain = SampleStore()
        for key in window.plots.store.keys():  # noqa: SIM118 - a SampleStore, not a dict
            add_column(plain, str(key), *window.plots.store.view(key))
        window.plots.set_store(plain, (t0, t1))
        settle(app)
        flat = frames(app, window, wide, args.frames)
        print(f"scrub (goal {SCRUB_GOAL_FPS:g} frames/s = {1000 / SCRUB_GOAL_FPS:.0f} ms per "
              f"frame), {SPAN_S:g} s window sweeping: {sweeping.text()}")
        print(f"scrub, cursor only, whole recording in view: {cursoring.text()}")
        print(f"scrub, {WIDE_S:g} s window sweeping (zoomed out): {pyramids.text()}; the same "
              f"without the min/max pyramids: {flat.text()}")
        print(f"baseline, the live plot panel's frame (the same 4 x 8 curves, the same window "
              f"moving): {live.text()}; CPU per frame x{sweeping.cpu_ms / live.cpu_ms:.2f} "
              f"(sweeping) / x{cursoring.cpu_ms / live.cpu_ms:.2f} (cursor only)")
        if args.compare:
            for name, on, off in ((f"{SPAN_S:g} s", sweeping, sweeping_off),
                                  (f"{WIDE_S:g} s", pyramids, pyramids_off)):
                print(f"economies, {name} window sweeping: without them {off.text()}; "
                      f"with them x{on.cpu_ms / off.cpu_ms:.2f} the CPU per frame, "
                      f"x{on.fps / off.fps:.2f} the frames/s")
        print(f"load average (1 min) at the end of the scrubbing: {load()}")
        window.close()
        if args.no_cold:
            return

        cold = Path(tmp) / "cold.mcap"
        write(cold, args.cold_seconds)
        cache_path(cold).unlink()
        started = time.perf_counter()
        rec = open_recording(cold, cache=False)
        took = time.perf_counter() - started
        print(f"cold open without the cache ({args.cold_seconds:g} s recording, "
              f"{rec.messages:,} messages): {took:.2f} s = {rec.messages / took:,.0f} "
              f"messages/s; at that rate the {args.minutes:g}-minute one would take "
              f"{messages / (rec.messages / took):.0f} s")


if __name__ == "__main__":
    main()
