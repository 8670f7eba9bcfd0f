"""Simulated-robot benchmark: headless real-time factor, and where the time goes.

Runs, in one invocation and for the same simulated time:

* **physics alone**: the body's physics steps (2 ms, ``World.step``) with nothing else, the
  baseline;
* **firmware alone**: the firmware library ticking with silent buses and no IMU (C only);
* **full**: the real firmware on the body, as ``sim://?realtime=0`` and ``workbench sim run``
  do: physics, the emulated Dynamixel buses, the ADC samples at 4 kHz, the firmware's 10 ms
  ticks; the status polls answered by the library from the body's standing answers
  (``firmware_bridge.simbody.polling``), their values and the ADC samples computed there from
  the body's arrays;
* **full, byte-level**: the same with every bus packet handed to the Python emulators through
  a ctypes callback and the samples made with numpy (``SimRobot(canned_replies=False,
  library_values=False)``, the path before the standing answers).

For each it prints the real-time factor by the wall clock and by the CPU time of the thread
(``time.thread_time``, what one core spends, less dependent on the machine's load than the
wall clock), the full runs' cost relative to physics alone, and the status queries per cycle
the servos answered. ``--breakdown`` adds a table of the full run's CPU time per 10 ms cycle by
part (physics step, body glue, ADC, standing answers, firmware and bus). Run:
``PYTHONPATH=. .venv/bin/python bench/sim.py [--seconds S] [--repeat N] [--breakdown]``
(``FIRMWARE_BRIDGE_NATIVE`` as for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import mujoco  # noqa: E402

from firmware_bridge.sim.library import SimLibrary  # noqa: E402
from firmware_bridge.sim.robot import SimRobot  # noqa: E402
from firmware_bridge.sim.runner import CYCLE_US  # noqa: E402
from firmware_bridge.simbody import World  # noqa: E402

Timing = tuple[float, float]  # wall s, CPU s


def _timed(run: Callable[[], None]) -> Timing:
    wall, cpu = time.perf_counter(), time.thread_time()
    run()
    return time.perf_counter() - wall, time.thread_time() - cpu


def physics_alone(seconds: float) -> Timing:
    world = World(seed=0)
    steps = round(seconds / world.timestep)

    def run() -> None:
        for _ in range(steps):
            world.step()

    return _timed(run)


def firmware_alone(library: SimLibrary, cycles: int) -> Timing:
    library.init(None)

    def run() -> None:
        for _ in range(cycles):
            library.advance_us(CYCLE_US)

    return _timed(run)


def full(library: SimLibrary, cycles: int, canned: bool,
         parts: dict[str, float] | None = None) -> tuple[Timing, float]:
    library.init(None)
    robot = SimRobot(library, seed=0, canned_replies=canned, library_values=canned)
    restore = _instrument(robot, parts) if parts is not None else (lambda: None)
    try:
        def run() -> None:
            for _ in range(cycles):
                robot.advance_us(CYCLE_US)

        timing = _timed(run)
        replies = sum(bus.stats.replies for bus in robot.world.buses)
        if robot.ground_truth().fallen:
            raise SystemExit("the robot fell while standing: the benchmark is not valid")
    finally:
        restore()
        robot.close()
    return timing, replies / cycles


# Parts of the full run, each the CPU time spent inside some calls (nested calls are taken out
# of the part that makes them, so the parts add up to the whole).
_PARTS = {
    "physics step (mj_step)": [("mujoco", "mj_step")],
    "body glue (World.step around it)": [("world", "step")],
    "ADC samples (noise, feed)": [("world", "take_adc_samples"), ("library", "adc_feed"),
                                  ("library", "adc_feed_from"), ("robot", "_feed_sensed"),
                                  ("world", "take_adc_noise")],
    "standing answers (per step, rebuilds, booking)": [
        ("robot", "_leave_tails"), ("robot", "_rebuild_answers"), ("robot", "_book_answers")],
    "bus packets in Python (emulators)": [("bus0", "transmit"), ("bus1", "transmit")],
    "firmware, C (advance_us)": [("library", "advance_us")],
}


def _instrument(robot: SimRobot, parts: dict[str, float]) -> Callable[[], None]:
    """Wrap the calls of each part with CPU timers; returns the undo."""
    owners: dict[str, Any] = {"mujoco": mujoco, "world": robot.world,
                              "library": robot.library, "robot": robot,
                              **{f"bus{b}": bus for b, bus in enumerate(robot.world.buses)}}
    stack: list[float] = []  # time of nested parts, per active call
    undo: list[Callable[[], None]] = []
    for part, calls in _PARTS.items():
        parts.setdefault(part, 0.0)
        for owner_name, name in calls:
            owner = owners[owner_name]
            if not hasattr(owner, name):
                continue  # an older tree without this call
            inner = getattr(owner, name)

            def timed(*args: Any, _inner: Any = inner, _part: str = part, **kw: Any) -> Any:
                start = time.thread_time()
                stack.append(0.0)
                try:
                    return _inner(*args, **kw)
                finally:
                    spent = time.thread_time() - start
                    nested = stack.pop()
                    parts[_part] += spent - nested
                    if stack:
                        stack[-1] += spent

            setattr(owner, name, timed)
            if owner is mujoco:
                undo.append(lambda _o=owner, _n=name, _f=inner: setattr(_o, _n, _f))
            else:
                undo.append(lambda _o=owner, _n=name: delattr(_o, _n))
    return lambda: [u() for u in reversed(undo)] and None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--breakdown", action="store_true",
                        help="also a full run with the CPU time per part")
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs of each, interleaved; the fastest counts (a loaded machine)")
    args = parser.parse_args(argv)
    cycles = round(args.seconds * 1e6 / CYCLE_US)
    simulated = cycles * CYCLE_US / 1e6
    parts: dict[str, float] = {}
    best: dict[str, Timing] = {}

    def keep(name: str, t: Timing) -> None:
        best[name] = min(best.get(name, t), t, key=lambda x: x[1])

    with SimLibrary.claim() as library:
        for _ in range(max(1, args.repeat)):
            keep("physics", physics_alone(simulated))
            keep("firmware", firmware_alone(library, cycles))
            timing, queries = full(library, cycles, canned=True)
            keep("fast", timing)
            timing, slow_queries = full(library, cycles, canned=False)
            keep("slow", timing)
        physics, firmware, fast, slow = (best[k] for k in ("physics", "firmware", "fast", "slow"))
        if args.breakdown:
            instrumented, _ = full(library, cycles, canned=True, parts=parts)
        canned = getattr(library, "has_canned_replies", False)  # an older tree has neither

    def line(name: str, t: Timing, note: str = "") -> str:
        return (f"  {name:18s} {simulated / t[0]:7.1f}x real time by the wall clock, "
                f"{simulated / t[1]:7.1f}x by CPU ({t[1] / cycles * 1e6:5.0f} us CPU per 10 ms "
                f"cycle){note}")

    print(f"simulated {simulated:g} s ({cycles} firmware ticks), headless, one thread"
          + (f", fastest of {args.repeat}" if args.repeat > 1 else ""))
    print(line("physics alone", physics))
    print(line("firmware alone", firmware, ", silent buses"))
    print(line("full", fast, f"; {fast[1] / physics[1]:.2f}x the CPU of physics alone"
               + ("" if canned else " [library without standing answers: byte-level]")))
    print(line("full, byte-level", slow, f"; {slow[1] / physics[1]:.2f}x"))
    print(f"  standing answers vs byte-level: {slow[1] / fast[1]:.2f}x less CPU")
    print(f"  status queries answered per cycle (both buses): {queries:.1f} "
          f"(byte-level {slow_queries:.1f})")
    if args.breakdown:
        total = instrumented[1]
        print(f"\nCPU per 10 ms cycle of a full run, by part (timers included, "
              f"{total / cycles * 1e6:.0f} us):")
        rest = total - sum(parts.values())
        for part, spent in [*parts.items(), ("rest (coupling loop, timers)", rest)]:
            print(f"  {part:48s} {spent / cycles * 1e6:6.0f} us  {spent / total:6.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
