"""Simulated-robot benchmark: headless real-time factor and the Python overhead per tick.

Runs, in one invocation and for the same simulated time:

* **physics alone**: MuJoCo steps of the body (2 ms) with nothing else, the baseline;
* **firmware alone**: the firmware library ticking with silent buses and no IMU (C only);
* **full**: the real firmware on the body, as ``sim://?realtime=0`` and ``workbench sim run``
  do: physics, the emulated Dynamixel buses answering every packet (ctypes callbacks), the
  ADC samples at 4 kHz, the firmware's 10 ms ticks.

It prints each one's real-time factor, the full run's cost relative to physics alone, the
Python overhead per firmware tick (full minus physics alone minus firmware alone, per 10 ms
cycle) and the status queries per cycle the servos answered. Run:
``PYTHONPATH=. .venv/bin/python bench/sim.py [--seconds S]`` (``FIRMWARE_BRIDGE_NATIVE`` as
for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from firmware_bridge.sim.library import SimLibrary  # noqa: E402
from firmware_bridge.sim.robot import SimRobot  # noqa: E402
from firmware_bridge.sim.runner import CYCLE_US  # noqa: E402
from firmware_bridge.simbody import World  # noqa: E402


def physics_alone(seconds: float) -> float:
    world = World(seed=0)
    steps = round(seconds / world.timestep)
    started = time.perf_counter()
    for _ in range(steps):
        world.step()
    return time.perf_counter() - started


def firmware_alone(library: SimLibrary, cycles: int) -> float:
    library.init(None)
    started = time.perf_counter()
    for _ in range(cycles):
        library.advance_us(CYCLE_US)
    return time.perf_counter() - started


def full(library: SimLibrary, cycles: int) -> tuple[float, float]:
    library.init(None)
    robot = SimRobot(library, seed=0)
    try:
        started = time.perf_counter()
        for _ in range(cycles):
            robot.advance_us(CYCLE_US)
        wall = time.perf_counter() - started
        replies = sum(bus.stats.replies for bus in robot.world.buses)
        if robot.ground_truth().fallen:
            raise SystemExit("the robot fell while standing: the benchmark is not valid")
    finally:
        robot.close()
    return wall, replies / cycles


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args(argv)
    cycles = round(args.seconds * 1e6 / CYCLE_US)
    simulated = cycles * CYCLE_US / 1e6
    physics = physics_alone(simulated)
    with SimLibrary.claim() as library:
        firmware = firmware_alone(library, cycles)
        full_wall, queries = full(library, cycles)
    overhead_us = (full_wall - physics - firmware) / cycles * 1e6
    print(f"simulated {simulated:g} s ({cycles} firmware ticks), headless")
    print(f"  physics alone    {simulated / physics:8.1f}x real time "
          f"({physics / cycles * 1e6:6.0f} us per 10 ms cycle)")
    print(f"  firmware alone   {simulated / firmware:8.1f}x real time "
          f"({firmware / cycles * 1e6:6.0f} us per cycle, silent buses)")
    print(f"  full simulation  {simulated / full_wall:8.1f}x real time "
          f"({full_wall / cycles * 1e6:6.0f} us per cycle; {full_wall / physics:.2f}x the cost "
          "of physics alone)")
    print(f"  Python overhead per firmware tick: {overhead_us:.0f} us "
          f"({overhead_us / (physics / cycles * 1e6):.2f}x physics alone) for the bus and "
          "sensor emulation and the coupling")
    print(f"  status queries answered per cycle (both buses): {queries:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
