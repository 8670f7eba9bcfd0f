"""GUI responsiveness: how long the window's GUI thread stalls while it works, against idle.

The real ``MainWindow`` opens offscreen. First it sits idle, not connected (the baseline);
then, on ``sim://``, it goes through what a user does in the first minute: connect, drop
variables onto plots (several streamed curves), open structs in the tree with its live
refresh on, fill the watch list, set the protocol log to debug (every frame logged), start a
live push run in the tuning dock, and keep streaming. A 5 ms ``QTimer`` heartbeat on the GUI
thread records, tick by tick, how late it came (its gap less 5 ms): any event a user causes
waits that long at worst. Per phase, and over the whole busy run, it prints the maximum and
the 99th percentile stall, the number of stalls over 50 ms (the issue's bound), and the ratio
of the busy run's figures to the idle baseline's measured in the same invocation. A watchdog
thread samples the GUI thread's Python stack whenever a tick is over 30 ms late and prints
the functions the stalls were spent in (``--top``), which is where to look first. The load
average is printed with the figures, since other work on the machine stretches them; the
share of a core the GUI thread itself used in each phase is printed too, which it does not.

    QT_QPA_PLATFORM=offscreen PYTHONPATH=. .venv/bin/python bench/gui_responsiveness.py \
        [--seconds 20] [--idle 4] [--top 12] [--profile]
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import os
import pstats
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np
from PySide6.QtCore import QCoreApplication, QEventLoop, QStandardPaths, Qt, QTimer

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_actions import ActionMeter, MeteredApplication, name_deliveries

HEARTBEAT_MS = 5
BOUND_MS = 50.0  # the bound on one action of the GUI thread
SPLIT_MS = 10.0  # ticks later than this have their gap split by where the time went
SAMPLE_AFTER_S = 0.030  # the watchdog samples the GUI thread's stack past this lateness
PLOTTED = (["attitude_state", "robot_gyro_rad_s"],
           ["sched_stats.cycle_counter", "sched_stats.max_cycle_ns"])
OPENED = ("balance_state", "attitude_state", "sched_stats")
WATCHED = ["fw_led_blink_ms", "fw_cycle_warn_fraction", "sched_stats.cycle_counter",
           "attitude_state", "robot_gyro_rad_s[0]"]


@dataclass
class Phase:
    name: str
    stalls_ms: list[float] = field(default_factory=list)
    # Wall and GUI-thread CPU time at the start, then spent: the share of a core the GUI
    # thread used, which the machine's load does not stretch as it stretches the stalls.
    wall_s: float = field(default_factory=time.perf_counter)
    cpu_s: float = field(default_factory=time.thread_time)
    # Of the ticks late by over SPLIT_MS: their gaps split into the GUI thread's own CPU
    # time, its wait on the OS run queue and the rest, blocked (s).
    late_split: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    # CPU ms the GUI thread took for a fixed piece of work at the start and end of the phase.
    reference_ms: list[float] = field(default_factory=list)

    def close(self) -> None:
        self.wall_s = time.perf_counter() - self.wall_s
        self.cpu_s = time.thread_time() - self.cpu_s
        self.reference_ms.append(reference_cpu_ms())

    def speed(self, idle: Phase) -> float:
        """How fast a CPU the GUI thread got in this phase, against the idle baseline: the
        other programs on the cores (hyperthreads, caches) stretch CPU time too, if less."""
        if not self.reference_ms or not idle.reference_ms:
            return 1.0
        return min(idle.reference_ms) / (sum(self.reference_ms) / len(self.reference_ms))

    @property
    def cpu_share(self) -> float:
        return self.cpu_s / self.wall_s if self.wall_s > 0 else 0.0

    def figures(self) -> tuple[float, float, int, int]:
        """(max, p99, ticks, stalls over the bound)."""
        if not self.stalls_ms:
            return 0.0, 0.0, 0, 0
        values = np.array(self.stalls_ms)
        return (float(values.max()), float(np.percentile(values, 99)), len(values),
                int((values > BOUND_MS).sum()))


def reference_cpu_ms() -> float:
    """The GUI thread's CPU time (ms) for a fixed mix of interpreter and numpy work, the
    least of five tries (a try the OS cut into is not one the work made slower)."""
    values = np.arange(4096, dtype=float)
    best = float("inf")
    for _ in range(5):
        started = time.thread_time()
        total = 0.0
        for k in range(20_000):
            total += k * 0.5
        for _ in range(50):
            total += float(np.sqrt(values).sum())
        best = min(best, (time.thread_time() - started) * 1000.0)
    return best


class Heartbeat:
    """A 5 ms timer on the GUI thread; each tick's lateness goes to the current phase."""

    def __init__(self, meter: ActionMeter | None = None) -> None:
        self.meter = meter
        self.phases: list[Phase] = []
        self.last = time.perf_counter()
        self.timer = QTimer()
        self.timer.setObjectName("heartbeat (the bench's)")
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(HEARTBEAT_MS)
        self.timer.timeout.connect(self._tick)
        self.clocks = self._clocks()

    def _clocks(self) -> tuple[float, float]:
        """(own CPU s, OS run-queue wait s) of the GUI thread so far."""
        queued = self.meter.run_queue_s() if self.meter is not None else None
        return time.thread_time(), queued or 0.0

    def start(self, name: str) -> None:
        if self.phases:
            self.phases[-1].close()
        self.phases.append(Phase(name, reference_ms=[reference_cpu_ms()]))
        if self.meter is not None:
            self.meter.phase = name
        self.last = time.perf_counter()
        if not self.timer.isActive():
            self.timer.start()

    def _tick(self) -> None:
        now = time.perf_counter()
        late_ms = max(0.0, (now - self.last) * 1000.0 - HEARTBEAT_MS)
        phase = self.phases[-1]
        phase.stalls_ms.append(late_ms)
        clocks = self._clocks()
        if late_ms > SPLIT_MS:
            # The event loop does not sleep past a due timer: what the thread did not spend
            # running or runnable after its first 5 ms (the timer's own idle wait) it spent
            # blocked, on the GIL or a lock.
            cpu = clocks[0] - self.clocks[0]
            queued = clocks[1] - self.clocks[1]
            blocked = max(0.0, now - self.last - HEARTBEAT_MS / 1000.0 - cpu - queued)
            for k, value in enumerate((cpu, queued, blocked)):
                phase.late_split[k] += value
        self.clocks = clocks
        self.last = now


class Watchdog(threading.Thread):
    """Samples the GUI thread's stack while the heartbeat is late: where the stalls go."""

    def __init__(self, beat: Heartbeat, main_id: int) -> None:
        super().__init__(daemon=True, name="stall-watchdog")
        self.beat, self.main_id = beat, main_id
        self.sites: collections.Counter[str] = collections.Counter()
        # The longest stalls: (length ms, phase, the workbench frames seen in most samples).
        self.episodes: list[tuple[float, str, collections.Counter[str]]] = []
        self.stop = threading.Event()

    def run(self) -> None:
        episode_of: float | None = None
        chains: collections.Counter[str] = collections.Counter()
        while not self.stop.wait(0.005):
            late = time.perf_counter() - self.beat.last
            if late < SAMPLE_AFTER_S:
                if episode_of is not None and self.beat.last != episode_of:
                    self.episodes.append((self.beat.phases[-1].stalls_ms[-1]
                                          if self.beat.phases[-1].stalls_ms else 0.0,
                                          self.beat.phases[-1].name, chains))
                    episode_of, chains = None, collections.Counter()
                continue
            if episode_of != self.beat.last:
                episode_of, chains = self.beat.last, collections.Counter()
            frame = sys._current_frames().get(self.main_id)
            if frame is None:
                continue
            # The meter's own frames are not where the time goes.
            stack = [f for f in traceback.extract_stack(frame)
                     if not f.filename.endswith("gui_actions.py")]
            if not stack:
                continue
            chains[" < ".join(f"{_short(f.filename)}:{f.lineno} {f.name}" for f in
                              reversed([f for f in stack if "/workbench/" in f.filename][-3:]))
                   or "(outside the workbench)"] += 1
            # The innermost frame of the workbench (the code to fix), and what it was in.
            ours = [f for f in stack if "/workbench/" in f.filename]
            inner = stack[-1]
            if ours:
                site = ours[-1]
                where = f"{_short(site.filename)}:{site.lineno} {site.name}"
                if inner is not site:
                    where += f"  (in {_short(inner.filename)} {inner.name})"
            else:
                where = f"{_short(inner.filename)}:{inner.lineno} {inner.name}"
            self.sites[where] += 1


def _short(path: str) -> str:
    for marker in ("/workbench/", "/site-packages/", "/firmware_bridge/"):
        if marker in path:
            return marker.strip("/") + "/" + path.split(marker, 1)[1]
    return os.path.basename(path)


def spin(seconds: float, until: Callable[[], bool] | None = None) -> bool:
    """Run the real event loop for ``seconds`` (or until ``until()`` holds, checked every
    20 ms); True if it held (always, without ``until``)."""
    loop = QEventLoop()
    held = [until is None]
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    check = QTimer()
    if until is not None:
        def test() -> None:
            if until():
                held[0] = True
                loop.quit()

        check.timeout.connect(test)
        check.start(20)
    loop.exec()
    check.stop()
    return held[0]


def run(seconds: float, idle_s: float, profiler: Any = None, meter: ActionMeter | None = None
        ) -> tuple[list[Phase], Watchdog, dict[str, str]]:
    QStandardPaths.setTestModeEnabled(True)  # no settings or last session of the user's
    QCoreApplication.setOrganizationName("workbench-bench")
    app = MeteredApplication.instance() or MeteredApplication([])
    MeteredApplication.meter = meter
    from workbench.gui.gc_guard import SETTLE_AT_START_MS, collect_in_gui_thread
    from workbench.gui.main_window import MainWindow
    from workbench.model.link_worker import LinkSettings, LinkState
    from workbench.model.records import LogLevel

    collect_in_gui_thread(app)  # as the window's entry point does: its collections count too
    reference_cpu_ms()  # the first run pays for numpy's first calls: not a speed
    if meter is not None:
        name_deliveries(meter)
    window = MainWindow(retry_interval=0.5)
    window.resize(1366, 768)
    window.show()
    beat = Heartbeat(meter)

    def act(kind: str, action: Callable[[], object]) -> None:
        if meter is None:
            action()
        else:
            meter.user(kind, action)

    watchdog = Watchdog(beat, threading.main_thread().ident or 0)
    notes: dict[str, str] = {}
    # The first layout and paint, and the collector's first settle (gc_guard), which the
    # window does once at start: not part of any figure.
    spin(SETTLE_AT_START_MS / 1000.0 + 0.5)

    beat.start("idle window (baseline)")
    if meter is not None:
        meter.on = True
    watchdog.start()
    spin(idle_s)

    storage = os.path.join(tempfile.mkdtemp(prefix="gui-bench-"), "params.bin")
    if profiler is not None:
        profiler.enable()  # the GUI thread only: where its own time goes
    beat.start("connect to sim://")
    started = time.perf_counter()
    act("user: connect", lambda: window.connect_to(LinkSettings(f"sim://?storage={storage}")))
    if not spin(30.0, lambda: window.bridge.state is LinkState.CONNECTED
                and window.bridge.info is not None):
        raise SystemExit("sim:// did not connect within 30 s")
    notes["connect"] = f"{time.perf_counter() - started:.2f} s to connected"
    # The command bar builds a group per event-loop turn ("timer of CommandPanel" above).
    spin(5.0, lambda: not window.commands.building())
    notes["connect"] += f", {time.perf_counter() - started:.2f} s to the whole command bar"
    spin(1.0)
    share = max(seconds, 8.0) / 8.0

    beat.start("drop variables onto plots")
    started = time.perf_counter()
    act("user: drop onto a new plot", lambda: window.plots.add_plot(PLOTTED[0]))
    # The drop's first curves come with it, the rest a slice per turn ("timer curve feed").
    spin(10.0, lambda: not window.plots.curves_pending())
    notes["big drop"] = (f"{len(window.plots.views[0].items)} curves, all there "
                         f"{time.perf_counter() - started:.2f} s after the drop")
    spin(share / 2)
    act("user: drop onto a plot",
        lambda: window.plots.add_to_plot(window.plots.views[0], PLOTTED[1][:1]))
    act("user: drop onto a new plot", lambda: window.plots.add_plot(PLOTTED[1][1:]))
    spin(share)
    notes["curves"] = str(sum(len(v.state.curves) for v in window.plots.views))

    beat.start("tree: live on, structs opened")
    tree = window.tree
    act("user: tick live", lambda: tree.live_box.setChecked(True))
    for name in OPENED:
        def open_struct(name: str = name) -> None:
            index = tree.model.index_of_path(name)
            if index.isValid():
                tree.view.expand(index)
                tree.view.scrollTo(index)

        act("user: open a struct in the tree", open_struct)
        spin(share / len(OPENED))

    beat.start("watch list filled")
    act("user: add to the watch list", lambda: window.watch.model.add_paths(WATCHED))
    spin(share)

    beat.start("protocol log at debug")
    act("user: log level debug", lambda: window.log_panel.set_level(LogLevel.DEBUG))
    spin(share)

    beat.start("tuning: live push run")
    tuning = window.tuning
    tuning.push_at.setValue(0.5)
    before = len(tuning.runs)
    act("user: run a live push", tuning.run_push)
    finished = spin(20.0, lambda: len(tuning.runs) > before and tuning.live_token is None)
    notes["push run"] = "finished" if finished else "not finished within 20 s"

    beat.start("everything streaming")
    spin(max(share * 2, 2.0))
    beat.timer.stop()
    beat.phases[-1].close()
    if meter is not None:
        meter.on = False
    if profiler is not None:
        profiler.disable()
    watchdog.stop.set()
    watchdog.join(1.0)
    notes["stream"] = window.plots.status.text()
    window.shutdown()
    window.deleteLater()
    app.processEvents()
    return beat.phases, watchdog, notes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="rough length of the busy part (the push run takes what it takes)")
    parser.add_argument("--idle", type=float, default=4.0, help="seconds of idle baseline")
    parser.add_argument("--top", type=int, default=12, help="stall sites listed")
    parser.add_argument("--switch-ms", type=float, default=None,
                        help="the interpreter's thread switch interval for this run (an "
                             "experiment: the default is 5 ms)")
    parser.add_argument("--no-actions", action="store_true",
                        help="do not time each action (QApplication.notify left alone)")
    parser.add_argument("--profile", action="store_true",
                        help="also profile the GUI thread over the busy phases (cProfile)")
    args = parser.parse_args()
    profiler = cProfile.Profile() if args.profile else None
    if args.switch_ms is not None:
        sys.setswitchinterval(args.switch_ms / 1000.0)
    meter = None if args.no_actions else ActionMeter()
    load_before = os.getloadavg()
    phases, watchdog, notes = run(args.seconds, args.idle, profiler, meter)
    load_after = os.getloadavg()

    print(f"load average before {load_before[0]:.2f} / after {load_after[0]:.2f} "
          f"(1 min) on {os.cpu_count()} CPUs")
    print("heartbeat lateness (wall clock: the OS scheduler's share included) and, per phase, "
          "the longest GUI-thread action by its own CPU time and by wall time")
    print("(speed: how fast a CPU the GUI thread got, against the idle baseline, by a fixed "
          "piece of work; act cpu@idle: the longest action's CPU time at the idle speed)")
    print(f"{'phase':34} {'max ms':>8} {'p99 ms':>8} {'ticks':>6} {'>50 ms':>7} "
          f"{'GUI CPU':>8} {'act cpu':>8} {'act p99':>8} {'act wall':>8} {'speed':>6} "
          f"{'cpu@idle':>8}")
    for phase in phases:
        peak, p99, ticks, over = phase.figures()
        acts = meter.summary([phase.name]) if meter is not None else (0.0,) * 5
        speed = phase.speed(phases[0])
        print(f"{phase.name:34} {peak:8.1f} {p99:8.1f} {ticks:6d} {over:7d} "
              f"{phase.cpu_share:7.0%} {acts[0]:8.1f} {acts[1]:8.1f} {acts[2]:8.1f} "
              f"{speed:6.2f} {acts[0] * speed:8.1f}")
    print(f"where the lateness of ticks over {SPLIT_MS:.0f} ms late went (s): the GUI "
          "thread's own CPU / waiting on the OS run queue / blocked (the GIL, a lock)")
    for phase in phases:
        cpu_s, queue_s, blocked_s = phase.late_split
        print(f"  {phase.name:32} {cpu_s:7.2f} {queue_s:7.2f} {blocked_s:7.2f}")
    idle = phases[0]
    busy = Phase("all busy phases", [s for p in phases[1:] for s in p.stalls_ms],
                 sum(p.wall_s for p in phases[1:]), sum(p.cpu_s for p in phases[1:]),
                 reference_ms=[r for p in phases[1:] for r in p.reference_ms])
    peak, p99, ticks, over = busy.figures()
    idle_peak, idle_p99, _, _ = idle.figures()
    busy_names = [p.name for p in phases[1:]]
    acts = meter.summary(busy_names) if meter is not None else (0.0,) * 5
    busy_speed = busy.speed(idle)
    print(f"{busy.name:34} {peak:8.1f} {p99:8.1f} {ticks:6d} {over:7d} "
          f"{busy.cpu_share:7.0%} {acts[0]:8.1f} {acts[1]:8.1f} {acts[2]:8.1f} "
          f"{busy_speed:6.2f} {acts[0] * busy_speed:8.1f}")
    print(f"busy / idle: max {peak / max(idle_peak, 0.1):.1f}×, "
          f"p99 {p99 / max(idle_p99, 0.1):.1f}× (idle max {idle_peak:.1f} ms, "
          f"p99 {idle_p99:.1f} ms)")
    if meter is not None:
        idle_acts = meter.summary([idle.name])
        print(f"actions, own CPU: busy max {acts[0]:.1f} ms, p99 {acts[1]:.1f} ms over "
              f"{acts[4]} actions; idle max {idle_acts[0]:.1f} ms, p99 {idle_acts[1]:.1f} ms "
              f"(busy / idle p99 {acts[1] / max(idle_acts[1], 0.01):.1f}×); the bound "
              f"{BOUND_MS:.0f} ms {'holds' if acts[0] <= BOUND_MS else 'is exceeded'} "
              f"in own CPU time (at the idle speed: max {acts[0] * busy_speed:.1f} ms, p99 "
              f"{acts[1] * busy_speed:.1f} ms)")
        if meter.undelivered:
            print(f"({meter.undelivered} events left undelivered: PySide gave their receiver "
                  "as no QObject)")
        cpu_s, queue_s, blocked_s = meter.split(busy_names)
        where = "" if meter.has_run_queue else " (no schedstat: run-queue wait counted as blocked)"
        print(f"GUI thread inside actions over the busy phases: own CPU {cpu_s:.2f} s, on the "
              f"OS run queue {queue_s:.2f} s, blocked (GIL, locks) {blocked_s:.2f} s{where}")
        for line in meter.report(busy_names, BOUND_MS, args.top,
                                 "busy phases, by kind of action (ms; queue and blocked: "
                                 "of the action with the longest wall time):"):
            print(line)
        for line in meter.nested_report(args.top):
            print(line)
    for key, value in notes.items():
        print(f"{key}: {value}")
    if watchdog.sites:
        total = sum(watchdog.sites.values())
        print(f"GUI thread in stalls over {SAMPLE_AFTER_S * 1000:.0f} ms, {total} samples "
              "of 5 ms, by site:")
        for site, count in watchdog.sites.most_common(args.top):
            print(f"  {count * 5:6d} ms  {site}")
    print("the longest stalls, with the workbench's frames (innermost first) sampled in them:")
    for length, phase, chains in sorted(watchdog.episodes, key=lambda e: -e[0])[:5]:
        print(f"  {length:6.0f} ms in {phase}:")
        for chain, count in chains.most_common(3):
            print(f"      {count * 5:5d} ms  {chain}")
    if profiler is not None:
        print("GUI thread over the busy phases, by own time:")
        pstats.Stats(profiler).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
