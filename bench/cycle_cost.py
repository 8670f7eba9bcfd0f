"""Instructions per control cycle of the firmware on an emulated Cortex-M3, against the thesis.

Boots the Cortex-M image under QEMU (mps2-an385) with ``-icount shift=0``, where one emulated
instruction is one nanosecond of virtual time, so the firmware's own cycle-time measurement
(``sched_stats.last_cycle_ns``, timer 0 at 25 MHz: 40 ns steps) is its instruction count.
It samples the control cycle's cost and the main loop's polling rate, then sets them next to
the thesis's figures (walk + IK + balance: 4 ms on a 160 MHz SH7211, 6 ms on a 50 MHz SH7145F)
and says what share of a 10 ms cycle the cost would be on a 72 MHz Cortex-M3, for three
cases: idle (torque off; the motion module stays selected), standing with balance (the stand
module, torque on), and walking with IK and balance (a WALK command at 0.1 m/s). The servo
UARTs are left unconnected, so every status query times out; the bus master's work happens
between cycles and does not count, but the ADC interrupts (4 kHz) that fall inside a cycle do.

    PYTHONPATH=. .venv/bin/python bench/cycle_cost.py [--elf ELF] [--samples N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from firmware_bridge.humanoid import HumanoidMotion, MotionModule
from firmware_bridge.qemu import QemuBoard, build_image, connect_when_up
from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.program import Program

CYCLE_PERIOD_NS = 10_000_000
CORTEX_M3_HZ = 72_000_000
THESIS = (  # (chip, clock Hz, measured ms per cycle with walk + IK)
    ("SH7211", 160_000_000, 4.0),
    ("SH7145F", 50_000_000, 6.0),
)
TIMER_STEP_NS = 40  # timer 0 counts at 25 MHz


def sample(session: Session, samples: int, timeout: float) -> dict[str, list[int]]:
    """Read the cycle statistics once per new control cycle, ``samples`` times."""
    costs: list[int] = []
    passes_per_cycle: list[int] = []
    last_cycle = session.read("sched_stats.cycle_counter")
    last_passes = session.read("cm_loop_passes")
    deadline = time.monotonic() + timeout
    while len(costs) < samples:
        if time.monotonic() > deadline:
            raise SystemExit(f"cycle_cost: only {len(costs)} samples in {timeout:g} s")
        stats = session.read("sched_stats")
        passes = session.read("cm_loop_passes")
        cycle = stats["cycle_counter"]
        if cycle == last_cycle:
            time.sleep(0.01)
            continue
        costs.append(stats["last_cycle_ns"])
        passes_per_cycle.append((passes - last_passes) // (cycle - last_cycle))
        last_cycle, last_passes = cycle, passes
    return {"cost": costs, "passes": passes_per_cycle, "max": [stats["max_cycle_ns"]],
            "overruns": [stats["overruns"]]}


def settle(session: Session, cycles: int = 20) -> None:
    """Let a few cycles pass after a change so the samples show the new state only."""
    start = session.read("sched_stats.cycle_counter")
    deadline = time.monotonic() + 30
    while session.read("sched_stats.cycle_counter") < start + cycles:
        if time.monotonic() > deadline:
            raise SystemExit("cycle_cost: the firmware stopped running control cycles")
        time.sleep(0.02)


def report(name: str, result: dict[str, list[int]]) -> None:
    costs = result["cost"]
    mean = statistics.fmean(costs)
    worst = max(result["max"][0], max(costs))
    m3_ms = worst / CORTEX_M3_HZ * 1000
    print(f"{name}: {mean:,.0f} instructions per cycle on average, {worst:,} at most "
          f"(resolution {TIMER_STEP_NS}), {len(costs)} cycles sampled, "
          f"overruns {result['overruns'][0]}")
    print(f"  on a 72 MHz Cortex-M3 at one instruction per clock: {m3_ms:.4f} ms, "
          f"{100 * m3_ms / 10:.4f} % of the 10 ms cycle")
    loop = statistics.median(result["passes"])
    if loop:
        print(f"  the main loop polls {loop:,.0f} times per cycle "
              f"(about {CYCLE_PERIOD_NS / loop:,.0f} instructions per pass)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elf", help="Cortex-M ELF (default: build it)")
    parser.add_argument("--samples", type=int, default=30)
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args(argv)

    image_elf = Path(args.elf) if args.elf else build_image().elf
    map_path = image_elf.with_suffix(".map")
    program = Program.load(image_elf, map_path if map_path.is_file() else None)
    print("thesis, walk + IK + balance per cycle:")
    for chip, hz, ms in THESIS:
        print(f"  {chip} at {hz / 1e6:.0f} MHz: {ms:.0f} ms = {hz * ms / 1000:,.0f} clock cycles "
              f"({ms * 10:.0f} % of 10 ms)")
    with QemuBoard.start(image_elf, icount="shift=0,align=off,sleep=off") as board, \
            connect_when_up(board.url, open_target, timeout=5.0) as target:
        session = Session(program, target)
        motion = HumanoidMotion(target)
        start = time.monotonic()
        while session.read("sched_stats.cycle_counter") < 5:
            if time.monotonic() - start > args.timeout:
                raise SystemExit("cycle_cost: the firmware runs no control cycles")
            time.sleep(0.02)
        motion.set_torque(False)
        settle(session)
        report("idle (torque off)", sample(session, args.samples, args.timeout))
        motion.set_torque(True)
        motion.select(MotionModule.STAND)
        settle(session)
        report("standing with balance", sample(session, args.samples, args.timeout))
        motion.walk(0.1)
        settle(session)
        report("walking with IK and balance (0.1 m/s)",
               sample(session, args.samples, args.timeout))
        motion.stop()
        start_real, start_virtual = time.monotonic(), session.read("sched_stats.uptime_ms")
        time.sleep(1.0)
        ratio = (session.read("sched_stats.uptime_ms") - start_virtual) / 1000 / (
            time.monotonic() - start_real)
        print(f"  emulation speed: {ratio:.2f} s of virtual time per second here")
    return 0


if __name__ == "__main__":
    sys.exit(main())
