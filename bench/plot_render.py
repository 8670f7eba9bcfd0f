"""Display benchmark: 32 channels at 1 kHz with 10 minutes of history, rendered offscreen.

A synthetic source thread writes 32 channels at 1 kHz into the ``SampleStore`` (in blocks of
10 ms, as stream records arrive) after the store was pre-filled with ten minutes of history;
four stacked plots of eight curves show the last 10 seconds. Two redraws are compared in the
same run: the Plots dock's own (only plots on screen, min/max columns of the pixel width
computed on the ring buffers in place, value axis with hysteresis) and a naive one that sets
every curve to its full buffer each frame and lets pyqtgraph autoscale.

Each is measured two ways. *Flat out*: frames back to back, a frame being the redraw plus the
event processing that paints every plot (a paint-event filter on each plot's viewport checks
that every frame really was painted); this gives the frames per second the GUI thread can
sustain and the time of one frame. *Live*: the dock's own timer at ``FRAME_HZ`` inside a Qt
event loop, as in the window, while a prober thread posts an event every ~10 ms (at random
phase) and the GUI thread notes how long each waited before it was handled: the latency any
input would see. It prints frames painted per second, the latency's 95th percentile and
maximum, and the memory of the store and of the process, which must not grow.

    QT_QPA_PLATFORM=offscreen PYTHONPATH=. .venv/bin/python bench/plot_render.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import collections
import os
import random
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np
from PySide6.QtCore import QCoreApplication, QEvent, QEventLoop, QObject, QTimer
from PySide6.QtWidgets import QApplication

from workbench.gui.plots.plot_panel import FRAME_HZ, PlotPanel

CHANNELS = 32
RATE_HZ = 1000
HISTORY_S = 600
SPAN_S = 10.0
PROBE_PERIOD_S = 0.01
FRAME_DEADLINE_S = 30.0  # a naive frame of 19 million points takes seconds; more is a hang


def fill(panel: PlotPanel) -> None:
    n = RATE_HZ * HISTORY_S
    t = np.arange(n) / RATE_HZ
    for i in range(CHANNELS):
        name = f"ch{i:02d}"
        panel.store.add(name, n)
        panel.store.append(name, t, np.sin(2 * np.pi * (0.5 + i * 0.1) * t) + 0.01 * i)


def source(panel: PlotPanel, stop: threading.Event, start_t: float) -> None:
    k = 0
    next_at = time.monotonic()
    while not stop.is_set():
        t = start_t + (k * 10 + np.arange(10)) / RATE_HZ
        for i in range(CHANNELS):
            panel.store.append(f"ch{i:02d}", t, np.sin(2 * np.pi * (0.5 + i * 0.1) * t))
        k += 1
        next_at += 0.01
        stop.wait(max(0.0, next_at - time.monotonic()))


class PaintCounter(QObject):
    """Which frame each plot's viewport last painted (what reached the offscreen surface).

    ``frame(fn)`` wraps a redraw so that each call that drew something (``fn`` returns True;
    the dock's own redraw does nothing when no sample came in since the last) starts a new
    frame; ``painted`` counts, per viewport, the frames it painted at least once (a repaint
    of the same frame is no frame).
    """

    def __init__(self, viewports: list[QObject]) -> None:
        super().__init__()
        self.current = 0
        self.last = {id(v): 0 for v in viewports}
        self.painted = {id(v): 0 for v in viewports}
        self.paints = 0
        for viewport in viewports:
            viewport.installEventFilter(self)

    def frame(self, redraw: Callable[[], bool]) -> Callable[[], bool]:
        def wrapped() -> bool:
            drew = redraw()
            self.current += drew
            return drew
        return wrapped

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        key = id(watched)
        if event.type() == QEvent.Type.Paint and key in self.last:
            self.paints += 1
            if self.last[key] != self.current:
                self.last[key] = self.current
                self.painted[key] += 1
        return False

    def all_painted(self) -> bool:
        return all(last == self.current for last in self.last.values())

    def frames(self) -> int:
        return min(self.painted.values())


class Probe(QObject):
    """Receives the prober's events on the GUI thread and records how long each waited."""

    TYPE = QEvent.Type(QEvent.registerEventType())

    def __init__(self) -> None:
        super().__init__()
        self.sent: collections.deque[float] = collections.deque()
        self.waits: list[float] = []

    def post(self) -> None:  # from the prober thread; events arrive in the order posted
        self.sent.append(time.perf_counter())
        QCoreApplication.postEvent(self, QEvent(self.TYPE))

    def event(self, event: QEvent) -> bool:
        if event.type() == self.TYPE:
            self.waits.append(time.perf_counter() - self.sent.popleft())
            return True
        return super().event(event)


@dataclass
class Result:
    rss_mib: float | None  # the process after this method's runs
    fps: float
    frame_p95_ms: float
    frame_max_ms: float
    live_fps: float
    latency_p95_ms: float
    latency_max_ms: float
    unpainted: int  # flat-out frames after which some plot had not been painted


def flat_out(app: QApplication, painted: PaintCounter, redraw: Callable[[], bool],
             seconds: float) -> tuple[float, float, float, int]:
    frame = painted.frame(redraw)
    busy: list[float] = []
    unpainted = 0
    start = time.monotonic()
    while time.monotonic() - start < seconds or not busy:
        t0 = time.perf_counter()
        if not frame():
            app.processEvents()  # no new sample yet: nothing to paint, as in the window
            continue
        deadline = t0 + FRAME_DEADLINE_S
        # Paint as the screen would: process events until every plot has painted the frame.
        while True:
            app.processEvents()
            if painted.all_painted():
                break
            if time.perf_counter() > deadline:
                unpainted += 1
                break
        busy.append(time.perf_counter() - t0)
    fps = len(busy) / (time.monotonic() - start)
    return fps, 1000 * float(np.percentile(busy, 95)), 1000 * max(busy), unpainted


def live(painted: PaintCounter, redraw: Callable[[], bool], seconds: float
         ) -> tuple[float, float, float]:
    frame = painted.frame(redraw)
    probe = Probe()
    stop = threading.Event()

    def prober() -> None:
        while not stop.wait(PROBE_PERIOD_S * random.uniform(0.5, 1.5)):
            probe.post()

    timer = QTimer()
    timer.setInterval(int(1000 / FRAME_HZ))
    timer.timeout.connect(frame)
    loop = QEventLoop()
    before = painted.frames()
    thread = threading.Thread(target=prober, daemon=True)
    start = time.monotonic()
    timer.start()
    thread.start()
    QTimer.singleShot(int(1000 * seconds), loop.quit)
    loop.exec()
    stop.set()
    thread.join()
    timer.stop()
    elapsed = time.monotonic() - start
    loop.processEvents()  # deliver the last probes
    frames = painted.frames() - before
    waits = probe.waits or [float("nan")]
    return (frames / elapsed, 1000 * float(np.percentile(waits, 95)), 1000 * max(waits))


def rss_mib() -> float | None:
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return None  # not Linux: the store's own size is still printed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per method and way")
    args = parser.parse_args()
    app = QApplication.instance() or QApplication([])
    panel = PlotPanel()
    panel.timer.stop()  # frames are driven here, to measure them
    panel.resize(1200, 900)
    panel.show()
    panel.state.history_s = HISTORY_S
    fill(panel)
    names = [f"ch{i:02d}" for i in range(CHANNELS)]
    for group in range(4):
        panel.add_plot(names[group * 8 : (group + 1) * 8])
    panel.span_s = SPAN_S
    app.processEvents()
    painted = PaintCounter([view.viewport() for view in panel.views])
    memory0, rss0 = panel.store.nbytes(), rss_mib()
    stop = threading.Event()
    feeder = threading.Thread(target=source, args=(panel, stop, HISTORY_S), daemon=True)
    feeder.start()

    def own() -> bool:
        drawn = panel._drawn_generation
        panel.refresh()
        return panel._drawn_generation != drawn

    def naive() -> bool:
        for view in panel.views:
            for curve in view.state.curves:
                t, v = panel.store.view(curve.path)
                view.items[curve.path].setData(t, v)
        t1 = panel.store.last_time() or 0.0
        panel.views[0].setXRange(t1 - SPAN_S, t1, padding=0)
        return True

    results = []
    for name, frame in (("own: on-screen, min/max columns", own),
                        ("naive: full buffers every frame", naive)):
        if frame is naive:
            for view in panel.views:
                view.enableAutoRange(axis="y")
        fps, p95, longest, unpainted = flat_out(app, painted, frame, args.seconds)
        live_fps, lat95, lat_max = live(painted, frame, args.seconds)
        results.append((name, Result(rss_mib(), fps, p95, longest, live_fps, lat95, lat_max,
                                     unpainted)))
    stop.set()
    feeder.join()
    points = RATE_HZ * HISTORY_S
    print(f"{CHANNELS} channels × {RATE_HZ} Hz, {HISTORY_S} s history ({points:,} points "
          f"each), 4 stacked plots of 8 curves showing {SPAN_S:g} s, 1200×900 offscreen, "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    live_title = f"----- live, timer at {FRAME_HZ} Hz -----"
    print(f"{'':34} {'----- flat out -----':>30}  {live_title:>36}")
    print(f"{'redraw':34} {'frames/s':>9} {'p95 (ms)':>9} {'max (ms)':>9}  "
          f"{'frames/s':>9} {'input p95 (ms)':>14} {'max (ms)':>9}")
    for name, r in results:
        print(f"{name:34} {r.fps:9.1f} {r.frame_p95_ms:9.1f} {r.frame_max_ms:9.1f}  "
              f"{r.live_fps:9.1f} {r.latency_p95_ms:14.1f} {r.latency_max_ms:9.1f}"
              + (f"   ({r.unpainted} frames not painted)" if r.unpainted else ""))
    rss = ""
    if rss0 is not None and all(r.rss_mib is not None for _, r in results):
        rss = "; process " + " → ".join(
            [f"{rss0:.0f} MiB at start"] + [f"{r.rss_mib:.0f} after {name.split(':')[0]}"
                                            for name, r in results])
    print(f"memory: store {memory0 / 2**20:.1f} → {panel.store.nbytes() / 2**20:.1f} MiB "
          f"over {4 * args.seconds:g}+ s of 1 kHz input{rss}")
    panel.shutdown()


if __name__ == "__main__":
    main()
