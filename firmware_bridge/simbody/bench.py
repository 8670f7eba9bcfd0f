"""Headless speed of the body: physics, servo bus and sensor emulation per 10 ms cycle.

Run ``python -m firmware_bridge.simbody.bench [SECONDS]``. Each simulated 10 ms cycle does what
the firmware's ``sim`` platform will do around a firmware tick: a SYNC_WRITE of goal positions
on both buses, as many status READs as fit into the rest of the cycle at 1 Mbaud (bytes,
return delays and replies timed by the bus emulator), the ADC samples of the cycle, and the
physics steps. It reports the real-time factor and the wall time per cycle. The firmware's own
compute time is not included here (it is C and small); the issue's bench/sim.py adds it.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

from . import dynamixel as dxl
from .joints import JOINTS
from .world import World

CYCLE_US = 10_000.0
READ_TIMEOUT_US = 600.0


@dataclass(frozen=True)
class CycleResult:
    queries_sent: int
    queries_answered: int
    bus_busy_until_us: float


def run_bus_cycle(bus: dxl.DynamixelBus, control: list[bytes], query_ids: list[int],
                  start_us: float, cycle_us: float = CYCLE_US,
                  first_query: int = 0) -> CycleResult:
    """Play one cycle of a bus master: control packets first, then round-robin READs of
    present position, speed and load (6 bytes) while a whole query still fits the cycle."""
    t = start_us
    byte = bus.byte_time_us
    for packet in control:
        t += len(packet) * byte
        for reply in bus.transmit(packet, t):
            t = max(t, reply.end_us)
    sent = answered = 0
    k = first_query
    while True:
        query = dxl.build_packet(query_ids[k % len(query_ids)], dxl.READ,
                                 bytes([dxl.PRESENT_POSITION, 6]))
        end_of_query = t + len(query) * byte
        # Give up the slot if even a prompt reply could not finish inside the cycle.
        if end_of_query + 12 * byte > start_us + cycle_us:
            break
        replies = bus.transmit(query, end_of_query)
        sent += 1
        k += 1
        if replies and replies[0].end_us <= end_of_query + READ_TIMEOUT_US + 12 * byte:
            answered += 1
            t = replies[0].end_us
        else:
            t = end_of_query + READ_TIMEOUT_US + 12 * byte
    return CycleResult(sent, answered, t)


def goal_sync_write(world: World, bus_index: int) -> bytes:
    blocks = {}
    for j, servo in zip(JOINTS, world.servos, strict=True):
        if j.bus == bus_index:
            goal = servo.goal_position
            blocks[j.servo_id] = bytes([goal & 0xFF, goal >> 8])
    return dxl.sync_write(dxl.GOAL_POSITION, blocks)


@dataclass(frozen=True)
class BenchResult:
    simulated_s: float
    wall_s: float
    realtime_factor: float
    wall_us_per_cycle: float
    queries_per_cycle: tuple[float, ...]  # answered status queries per cycle, per bus


def run(seconds: float = 10.0, seed: int = 0) -> BenchResult:
    world = World(seed=seed)
    ids = [[j.servo_id for j in JOINTS if j.bus == b] for b in range(len(world.buses))]
    cycles = max(1, round(seconds * 1e6 / CYCLE_US))
    steps = round(CYCLE_US * 1e-6 / world.timestep)
    answered = [0] * len(world.buses)
    started = time.perf_counter()
    for c in range(cycles):
        start_us = c * CYCLE_US
        for b, bus in enumerate(world.buses):
            result = run_bus_cycle(bus, [goal_sync_write(world, b)], ids[b], start_us,
                                   first_query=c * 7)
            answered[b] += result.queries_answered
        world.take_adc_samples()
        for _ in range(steps):
            world.step()
    wall = time.perf_counter() - started
    simulated = cycles * CYCLE_US * 1e-6
    return BenchResult(simulated, wall, simulated / wall, wall / cycles * 1e6,
                       tuple(a / cycles for a in answered))


def main(argv: list[str]) -> int:
    seconds = float(argv[0]) if argv else 10.0
    r = run(seconds)
    print(f"simulated {r.simulated_s:.1f} s in {r.wall_s:.2f} s: {r.realtime_factor:.1f}x "
          f"real time, {r.wall_us_per_cycle:.0f} us per 10 ms cycle; status queries per "
          f"cycle per bus: {', '.join(f'{q:.1f}' for q in r.queries_per_cycle)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
