"""Display benchmark: 32 channels at 1 kHz with 10 minutes of history, rendered offscreen.

A synthetic source thread writes 32 channels at 1 kHz into the ``SampleStore`` (in blocks of
10 ms, as stream records arrive) after the store was pre-filled with ten minutes of history;
the Plots dock redraws a 10-second window from its timer path (clip-to-view on the ring
buffers and peak downsampling to the pixel width) and, in the same run, a naive redraw sets
every curve to its full buffer each frame. For each it prints frames per second, the longest
time the GUI thread was busy in one frame (95th percentile and longest: what input waits
for at most), and the store's
memory, which must not grow.

    QT_QPA_PLATFORM=offscreen PYTHONPATH=. .venv/bin/python bench/plot_render.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import os
import threading
import time

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np
from PySide6.QtWidgets import QApplication

from workbench.plots.plot_panel import PlotPanel

CHANNELS = 32
RATE_HZ = 1000
HISTORY_S = 600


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


def run(app: QApplication, panel: PlotPanel, frame, seconds: float
        ) -> tuple[float, float, float]:
    busy_times: list[float] = []
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        t0 = time.perf_counter()
        frame()
        for view in panel.views:
            view.viewport().repaint()  # paint now, as the screen would
        app.processEvents()  # and answer whatever input came meanwhile
        busy_times.append(time.perf_counter() - t0)
    fps = len(busy_times) / (time.monotonic() - start)
    return fps, float(np.percentile(busy_times, 95)), max(busy_times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per method")
    args = parser.parse_args()
    app = QApplication.instance() or QApplication([])
    panel = PlotPanel()
    panel.timer.stop()  # frames are driven here, one after another, to measure their cost
    panel.resize(1200, 900)
    panel.show()
    panel.state.history_s = HISTORY_S
    fill(panel)
    names = [f"ch{i:02d}" for i in range(CHANNELS)]
    for group in range(4):
        panel.add_plot(names[group * 8 : (group + 1) * 8])
    panel.span_s = 10.0
    app.processEvents()
    memory0 = panel.store.nbytes()
    stop = threading.Event()
    feeder = threading.Thread(target=source, args=(panel, stop, HISTORY_S), daemon=True)
    feeder.start()

    def smart() -> None:
        panel._drawn_generation = -1
        panel.refresh()

    def naive() -> None:
        for view in panel.views:
            for curve in view.state.curves:
                t, v = panel.store.view(curve.path)
                view.items[curve.path].setData(t, v)
        panel.views[0].setXRange(panel.store.last_time() - 10, panel.store.last_time())

    results = []
    for name, frame in (("clip-to-view + peak downsampling", smart),
                        ("naive: full buffers every frame", naive)):
        results.append((name, *run(app, panel, frame, args.seconds)))
    stop.set()
    feeder.join()
    points = RATE_HZ * HISTORY_S
    print(f"{CHANNELS} channels × {RATE_HZ} Hz, {HISTORY_S} s history "
          f"({points:,} points each), 4 plots of 8 curves, offscreen")
    print(f"{'redraw':36} {'frames/s':>9} {'p95 frame (ms)':>15} {'longest (ms)':>13}")
    for name, fps, p95, longest in results:
        print(f"{name:36} {fps:9.1f} {1000 * p95:15.1f} {1000 * longest:13.1f}")
    print(f"store memory: {memory0 / 2**20:.1f} MiB before, {panel.store.nbytes() / 2**20:.1f} "
          f"MiB after {2 * args.seconds:g} s of 1 kHz input")
    panel.shutdown()


if __name__ == "__main__":
    main()
