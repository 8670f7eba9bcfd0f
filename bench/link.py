"""Link benchmark: round-trip time of a 4-byte read, and the wire cost of READ_MANY.

Measures, in one run, over ``sim://`` (in-process simulated robot, real-time pacing) and over
``socket://`` (the POSIX firmware, started here on a free local port):

* the round-trip time of READ_MEM of 4 bytes (median, mean, 99th percentile);
* the wire bytes (both directions) per payload byte of one READ_MANY of 32 four-byte
  variables against 32 single READ_MEMs of the same variables, and their ratio.

Unsolicited STATUS messages are switched off during the measurement so that only the
requests' own bytes are counted. Run: ``PYTHONPATH=. .venv/bin/python bench/link.py``
(``FIRMWARE_BRIDGE_NATIVE`` as for the tests; default: the installed build).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from firmware_bridge.native import POSIX_EXECUTABLE, native_path  # noqa: E402
from firmware_bridge.schemes import open_target  # noqa: E402
from firmware_bridge.target import Target  # noqa: E402

VARIABLES = 32


def round_trips(target: Target, count: int) -> list[float]:
    address = target.hello.anchor_address
    times = []
    for _ in range(count):
        start = time.perf_counter()
        target.read_memory(address, 4)
        times.append(time.perf_counter() - start)
    return times


def wire_bytes(target: Target, action) -> int:
    before = target.stats
    action()
    after = target.stats
    return (after.tx_bytes - before.tx_bytes) + (after.rx_bytes - before.rx_bytes)


def measure(name: str, url: str, count: int) -> dict[str, float]:
    with open_target(url) as target:
        target.status.set_period(0)
        target.status.get()  # one round trip, so nothing unsolicited is still on its way
        data = next(r for r in target.mem_regions() if r.writable)
        ranges = [(data.start + 4 * i, 4) for i in range(VARIABLES)]
        round_trips(target, 20)  # warm up
        times = round_trips(target, count)
        many = wire_bytes(target, lambda: target.read_many(ranges))
        single = wire_bytes(target, lambda: [target.read_memory(a, n) for a, n in ranges])
        payload = 4 * VARIABLES
    times.sort()
    return {
        "name": name,
        "median_ms": statistics.median(times) * 1e3,
        "mean_ms": statistics.fmean(times) * 1e3,
        "p99_ms": times[int(len(times) * 0.99) - 1] * 1e3,
        "many_per_byte": many / payload,
        "single_per_byte": single / payload,
    }


def start_posix(storage: Path) -> tuple[subprocess.Popen[bytes], str]:
    out = storage.with_suffix(".out")
    with open(out, "wb") as stdout:
        process = subprocess.Popen(
            [str(native_path(POSIX_EXECUTABLE)), "--listen", "127.0.0.1:0", "--storage",
             str(storage)],
            stdout=stdout,
            stderr=subprocess.DEVNULL,
        )
    deadline = time.monotonic() + 10
    while "\n" not in out.read_text():
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            raise SystemExit("humanoid_posix did not start")
        time.sleep(0.01)
    return process, "socket://" + out.read_text().split()[2]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="round trips per link")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        storage = Path(tmp) / "params.bin"
        results = [measure("sim://", f"sim://?storage={storage}", args.count)]
        process, url = start_posix(Path(tmp) / "posix.bin")
        try:
            results.append(measure("socket:// (humanoid_posix)", url, args.count))
        finally:
            process.terminate()
            process.wait(timeout=5)
    print(f"4-byte READ_MEM round trip, {args.count} requests")
    print(f"  {'link':<28}{'median':>10}{'mean':>10}{'p99':>10}")
    for r in results:
        cells = "".join(f"{r[k]:>8.3f}ms" for k in ("median_ms", "mean_ms", "p99_ms"))
        print(f"  {r['name']:<28}{cells}")
    print(f"\nwire bytes per payload byte, {VARIABLES} four-byte variables")
    print(f"  {'link':<28}{'READ_MANY':>11}{'32 x READ_MEM':>15}{'ratio':>8}")
    for r in results:
        ratio = r["single_per_byte"] / r["many_per_byte"]
        print(f"  {r['name']:<28}{r['many_per_byte']:>11.2f}{r['single_per_byte']:>15.2f}"
              f"{ratio:>7.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
