"""Link benchmark: target-side streaming against per-variable polling and the read planner.

32 four-byte variables (floats first, then other 4-byte numbers if the image has fewer floats)
are acquired from ``sim://`` in real time three ways, in one run, over the same link:
streaming every control cycle, polling with one READ_MEM per variable, and polling with the
read planner (one READ_MANY). For each it prints the samples per second achieved and the
share of the wire bytes (both directions, after framing, CRC and stuffing) that are sample
data. ``--minutes M`` adds a soak: streaming for M minutes, checking that no record is lost.

    PYTHONPATH=. .venv/bin/python bench/stream.py [--seconds 5] [--minutes 0]
"""

from __future__ import annotations

import argparse
import time

from firmware_bridge.codec import encode_frame
from firmware_bridge.protocol import Command, encode_read_mem
from firmware_bridge.schemes import open_target
from firmware_bridge.stream import Streamer
from workbench.acquire.planner import Want, plan_reads
from workbench.acquire.session import Session
from workbench.introspect.program import Program
from workbench.introspect.values import Codec

VARIABLES = 32


def pick_variables(program: Program, session: Session) -> list[tuple[str, int]]:
    floats, others = [], []
    regions = [r for r in session.target.mem_regions() if r.readable]
    for variable in program.variables:
        try:
            leaves = list(program.leaves(program.resolve(variable.name)))
        except Exception:
            continue
        for leaf in leaves:
            if leaf.address is None or leaf.size != 4 or leaf.is_bitfield:
                continue
            address = leaf.address + session.bias
            if not any(r.contains(address, 4) for r in regions):
                continue
            kind = Codec.leaf_kind(leaf.type)
            (floats if kind == "float" else others).append((leaf.path, address))
        if len(floats) >= VARIABLES:
            break
    chosen = (floats + others)[:VARIABLES]
    if len(chosen) < VARIABLES:
        raise SystemExit(f"only {len(chosen)} four-byte variables found")
    return chosen


def measure(target, action, seconds: float) -> tuple[int, int, float]:
    """(wire bytes both ways, sample bytes, elapsed s) while ``action()`` runs repeatedly."""
    before = target.stats
    useful = 0
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        useful += action()
    elapsed = time.monotonic() - start
    after = target.stats
    wire = (after.tx_bytes - before.tx_bytes) + (after.rx_bytes - before.rx_bytes)
    return wire, useful, elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per method")
    parser.add_argument("--minutes", type=float, default=0.0, help="streaming soak length")
    parser.add_argument("--url", default="sim://?storage=none")
    args = parser.parse_args()

    with open_target(args.url) as target:
        program = Program.load(target.elf_path)
        session = Session(program, target)
        chosen = pick_variables(program, session)
        kinds = sum(1 for p, _ in chosen if Codec.leaf_kind(program.resolve(p).type) == "float")
        print(f"{len(chosen)} variables of 4 bytes ({kinds} floats), control rate "
              f"{1e6 / target.hello.cycle_period_us:.0f} Hz, link {args.url}")
        size = 4 * len(chosen)
        results = []

        # Per-variable polling: one READ_MEM request per variable per poll.
        def per_variable() -> int:
            for _, address in chosen:
                target.read_memory(address, 4)
            return size

        wire, useful, elapsed = measure(target, per_variable, args.seconds)
        results.append(("poll, READ_MEM per variable", useful / size / elapsed, useful / wire))

        plan = plan_reads([Want(p, a, 4) for p, a in chosen], target.max_payload,
                          target.address_size)

        def planned() -> int:
            plan.read(target)
            return size

        wire, useful, elapsed = measure(target, planned, args.seconds)
        results.append((f"poll, read planner ({plan.requests} READ_MANY, "
                        f"{len(plan.ranges)} ranges)", useful / size / elapsed, useful / wire))

        streamer = Streamer(target)
        received = [0]

        def sink(handle, times, samples) -> None:
            received[0] += len(times)

        handle = streamer.configure(0, [(a, 4) for _, a in chosen], sink=sink)
        before = target.stats
        start = time.monotonic()
        streamer.start([handle])
        time.sleep(args.seconds)
        streamer.stop([handle])
        elapsed = time.monotonic() - start
        after = target.stats
        wire = (after.tx_bytes - before.tx_bytes) + (after.rx_bytes - before.rx_bytes)
        results.append((f"stream, every cycle ({handle.batch} samples per record)",
                        received[0] / elapsed, received[0] * size / wire))

        print(f"{'method':52} {'samples/s':>10} {'sample share of wire bytes':>28}")
        for name, rate, share in results:
            print(f"{name:52} {rate:10.1f} {100 * share:27.1f}%")
        print(f"stream lost samples: {handle.stats.lost_samples}")

        # A frame of the stream's commands for the record: what one poll costs on the wire.
        one_read = len(encode_frame(Command.READ_MEM, 0, encode_read_mem(0, 4, 8)))
        print(f"(one READ_MEM request frame is {one_read} bytes for 4 bytes of data)")

        if args.minutes > 0:
            handle = streamer.configure(0, [(a, 4) for _, a in chosen], sink=sink)
            received[0] = 0
            streamer.start([handle])
            end = time.monotonic() + args.minutes * 60
            while time.monotonic() < end:
                time.sleep(min(5.0, max(0.0, end - time.monotonic())))
            streamer.stop([handle])
            s = handle.stats
            print(f"soak {args.minutes:g} min: {s.samples} samples, {s.lost_samples} lost, "
                  f"{s.achieved_hz():.2f} Hz achieved (expected {handle.expected_hz:.0f}), "
                  f"unknown records {streamer.unknown_records}, bad {streamer.bad_records}")
        streamer.close()


if __name__ == "__main__":
    main()
