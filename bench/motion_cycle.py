"""Cost of one walking control cycle on the host, against the thesis's 4 ms on a 160 MHz SH7211.

Two measurements, both of the real firmware as the simulated robot runs it:

* **the firmware's own cycle time**: ``sched_stats.last_cycle_ns`` from the STATUS record,
  read after every cycle. The scheduler times its hooks with the platform clock (real
  time, CLOCK_MONOTONIC, on the host), so one cycle of sensors in, head path, the active module
  (walk with two leg IKs), balance, head reflex and servo output with the bus scheduling is
  what it measures. It runs twice: on the MuJoCo body (the emulated Dynamixel buses answer
  from Python callbacks, some of them inside the cycle, so this includes that coupling), and
  the firmware alone with silent buses (C only).
* **instructions per cycle** with valgrind's callgrind, which counts instructions repeatably:
  this script runs itself under ``valgrind --tool=callgrind --toggle-collect=sched_run_cycle``
  (only instructions inside the control cycle count) as a small driver of the sim library,
  firmware alone, once walking and once idle (standing, torque off), each for two lengths; the
  difference of the two lengths cancels start-up and the walk's gentle start, so the figure is
  that of steady walking. It reports walking per idle cycle in the same run.

Run: ``PYTHONPATH=. .venv/bin/python bench/motion_cycle.py [--cycles N] [--no-callgrind]``
(``FIRMWARE_BRIDGE_NATIVE`` names the build, as for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from firmware_bridge.humanoid import MotionCommand, encode_walk  # noqa: E402
from firmware_bridge.sim.direct import DirectLink  # noqa: E402
from firmware_bridge.sim.library import SimLibrary  # noqa: E402
from firmware_bridge.sim.robot import SimRobot  # noqa: E402

CYCLE_US = 10_000
WALK_SPEED_M_S = 0.15
SETTLE_CYCLES = 300  # 3 s: the walk is past its prepare phase and gentle start
THESIS_MS, THESIS_CHIP, THESIS_HZ = 4.0, "SH7211", 160_000_000


def _start(link: DirectLink, case: str) -> None:
    if case == "walk":
        link.request(MotionCommand.WALK, encode_walk(WALK_SPEED_M_S, 0.0, 0.0))
    elif case == "idle":
        link.request(MotionCommand.TORQUE, bytes([0]))
    else:
        raise ValueError(f"unknown case {case!r}")


def cycle_times(case: str, cycles: int, with_body: bool) -> list[int]:
    """``last_cycle_ns`` of every cycle after the settling time."""
    with SimLibrary.claim() as library:
        library.init(None)
        robot = SimRobot(library, seed=0) if with_body else None
        try:
            link = DirectLink(library)
            _start(link, case)
            advance = robot.advance_us if robot is not None else library.advance_us
            for _ in range(SETTLE_CYCLES):
                advance(CYCLE_US)
            times = []
            for _ in range(cycles):
                advance(CYCLE_US)
                times.append(link.status().last_cycle_ns)
            if robot is not None and robot.ground_truth().fallen:
                raise SystemExit("the robot fell: the measurement is not valid")
            return times
        finally:
            if robot is not None:
                robot.close()


def drive(case: str, cycles: int) -> None:
    """The callgrind driver: firmware alone, ``cycles`` cycles of ``case``."""
    with SimLibrary.claim() as library:
        library.init(None)
        _start(DirectLink(library), case)
        for _ in range(cycles):
            library.advance_us(CYCLE_US)


def callgrind_instructions(case: str, cycles: int) -> int:
    """Instructions executed inside ``sched_run_cycle`` over ``cycles`` cycles."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        command = ["valgrind", "--tool=callgrind", "--toggle-collect=sched_run_cycle",
                   f"--callgrind-out-file={out}", sys.executable, __file__,
                   "--drive", case, "--cycles", str(cycles)]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(f"valgrind failed ({done.returncode}):\n{done.stderr[-2000:]}")
        match = re.search(r"^(?:summary|totals):\s*(\d+)", out.read_text(), re.MULTILINE)
        if match is None:
            raise SystemExit("no instruction total in the callgrind output")
        return int(match.group(1))


def per_cycle(case: str, cycles: int) -> float:
    """Steady-state instructions per cycle: the difference of two run lengths."""
    short = callgrind_instructions(case, SETTLE_CYCLES)
    long = callgrind_instructions(case, SETTLE_CYCLES + cycles)
    return (long - short) / cycles


def _describe(times: list[int]) -> str:
    us = sorted(t / 1000.0 for t in times)
    p99 = us[min(len(us) - 1, round(0.99 * (len(us) - 1)))]
    return (f"median {statistics.median(us):7.1f} us, 99th percentile {p99:7.1f} us, "
            f"max {us[-1]:7.1f} us")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=500, help="measured cycles per case")
    parser.add_argument("--no-callgrind", action="store_true", help="skip the valgrind part")
    parser.add_argument("--drive", choices=("walk", "idle"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.cycles < 1:
        parser.error("--cycles must be at least 1")
    if args.drive:
        drive(args.drive, args.cycles)
        return 0

    thesis_us = THESIS_MS * 1000.0
    print(f"firmware's own cycle time (sched_stats.last_cycle_ns), {args.cycles} cycles each, "
          f"after {SETTLE_CYCLES} to settle; walking at {WALK_SPEED_M_S} m/s:")
    rows = (("walk, on the body", "walk", True), ("walk, firmware alone", "walk", False),
            ("idle (torque off), alone", "idle", False))
    medians = {}
    for label, case, body in rows:
        times = cycle_times(case, args.cycles, body)
        medians[label] = statistics.median(times) / 1000.0
        print(f"  {label:26s} {_describe(times)}")
    walk_us = medians["walk, firmware alone"]
    print(f"  thesis: {THESIS_MS:g} ms per walk cycle on a {THESIS_HZ / 1e6:g} MHz "
          f"{THESIS_CHIP}; this host's firmware-alone walk cycle is "
          f"{walk_us:.1f} us, {thesis_us / walk_us:.0f}x faster, "
          f"{walk_us / (CYCLE_US):.2%} of the 10 ms period")

    if args.no_callgrind:
        return 0
    if shutil.which("valgrind") is None:
        print("valgrind not found: no instruction counts (apt-get install valgrind)")
        return 1
    walk = per_cycle("walk", args.cycles)
    idle = per_cycle("idle", args.cycles)
    print(f"instructions per cycle (callgrind, inside sched_run_cycle, firmware alone, "
          f"steady state over {args.cycles} cycles):")
    print(f"  walk {walk:10.0f}   idle {idle:10.0f}   walk / idle {walk / idle:.2f}")
    print(f"  at the thesis's {THESIS_MS:g} ms the {THESIS_CHIP} spent "
          f"{THESIS_HZ * THESIS_MS / 1000:.0f} clock cycles per walk cycle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
