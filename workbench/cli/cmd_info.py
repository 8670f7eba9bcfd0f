"""``workbench info URL``: what firmware answers on a link, how the link is doing, its status.

Prints the HELLO fields (firmware, build-id, byte order, address size, payload limit, cycle
period, capabilities), a STATUS record and the link statistics; ``--json`` prints the same
as one JSON object for scripts (with the ELF and map paths when the target is ``sim://``).
Two STATUS records taken ``--sample`` seconds apart give the measured control-cycle rate, so
a glance tells whether the firmware really runs its 10 ms cycle.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from firmware_bridge.api import LinkTarget, StatusControl
from firmware_bridge.protocol import Capability
from firmware_bridge.schemes import open_target

from .common import print_json, require_part


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "info", help="show the firmware's handshake, status and link statistics"
    )
    parser.add_argument("url", help="sim://, socket://HOST:PORT or a serial device")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)"
    )
    parser.add_argument(
        "--sample",
        type=float,
        default=0.5,
        metavar="SECONDS",
        help="measure the control-cycle rate over this long (default 0.5; 0 to skip)",
    )
    parser.set_defaults(func=run)


def _cycle_rate(status: StatusControl, seconds: float) -> tuple[Any, float | None]:
    """Two STATUS records ``seconds`` apart: the later one and the cycles per second between."""
    first = status.get()
    if seconds <= 0:
        return first, None
    started = time.monotonic()
    time.sleep(seconds)
    second = status.get()
    elapsed = time.monotonic() - started
    return second, (second.cycle_counter - first.cycle_counter) / elapsed


def describe(target: LinkTarget, sample_seconds: float = 0.0) -> dict[str, Any]:
    """The facts ``info`` reports, as plain JSON-ready values."""
    hello = require_part(target, target.hello, "handshake")
    status, cycle_rate = _cycle_rate(require_part(target, target.status, "status"),
                                     sample_seconds)
    stats = require_part(target, target.stats, "link statistics")
    return {
        "url": target.url,
        "protocol_version": hello.protocol_version,
        "firmware": hello.firmware_name,
        "firmware_version": hello.firmware_version,
        "build_id": hello.build_id.hex(),
        "byte_order": hello.byte_order,
        "address_size": hello.address_size,
        "max_payload": hello.max_payload,
        "cycle_period_ms": hello.cycle_period_us / 1000,
        "capabilities": [flag.name.lower() for flag in Capability if flag in hello.capabilities],
        "anchor_symbol": hello.anchor_symbol,
        "anchor_address": hello.anchor_address,
        "cycle_counter": status.cycle_counter,
        "overruns": status.overruns,
        "cycle_rate_hz": cycle_rate,
        "status": status.as_dict(),
        "elf": str(target.elf_path) if target.elf_path else None,
        "map": str(target.map_path) if target.map_path else None,
        "link": {
            "tx_frames": stats.tx_frames,
            "tx_bytes": stats.tx_bytes,
            "rx_frames": stats.rx_frames,
            "rx_bytes": stats.rx_bytes,
            "crc_errors": stats.crc_errors,
            "bad_frames": stats.bad_frames,
            "lost_frames": stats.lost_frames,
            "retries": stats.retries,
            "mean_rtt_ms": None if stats.mean_rtt_s is None else stats.mean_rtt_s * 1000,
        },
    }


def _print_text(facts: dict[str, Any]) -> None:
    status = facts["status"]
    link = facts["link"]
    rtt = "-" if link["mean_rtt_ms"] is None else f"{link['mean_rtt_ms']:.2f} ms"
    rows = [
        ("firmware", f"{facts['firmware']} {facts['firmware_version']}"),
        ("protocol", str(facts["protocol_version"])),
        ("build id", facts["build_id"] or "(none)"),
        ("memory", f"{facts['byte_order']}-endian, {facts['address_size']}-byte addresses"),
        ("max payload", f"{facts['max_payload']} bytes"),
        ("cycle period", f"{facts['cycle_period_ms']:g} ms"),
        ("capabilities", ", ".join(facts["capabilities"]) or "(none)"),
        ("anchor", f"{facts['anchor_symbol']} at {facts['anchor_address']:#x}"),
    ]
    if facts["elf"]:
        rows.append(("elf", facts["elf"]))
    if facts["map"]:
        rows.append(("map", facts["map"]))
    rows += [
        ("cycles", f"{status['cycle_counter']} ({status['overruns']} overruns, "
                   f"uptime {status['uptime_ms'] / 1000:.2f} s)"),
        ("cycle rate", "-" if facts["cycle_rate_hz"] is None
                       else f"{facts['cycle_rate_hz']:.1f} cycles/s"),
        ("cycle time", f"last {status['last_cycle_ns'] / 1e6:.3f} ms, "
                       f"max {status['max_cycle_ns'] / 1e6:.3f} ms"),
        ("firmware rx", f"{status['rx_frames']} frames, {status['rx_crc_errors']} CRC errors, "
                        f"{status['rx_bad_frames']} bad, {status['rx_lost_frames']} lost"),
        ("link", f"sent {link['tx_frames']} frames ({link['tx_bytes']} bytes), received "
                 f"{link['rx_frames']} ({link['rx_bytes']} bytes), {link['crc_errors']} CRC "
                 f"errors, {link['bad_frames']} bad, {link['lost_frames']} lost, "
                 f"round trip {rtt}"),
    ]
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")


def run(args: argparse.Namespace) -> int:
    with open_target(args.url, timeout=args.timeout) as target:
        facts = describe(target, args.sample)
    if args.json:
        print_json(facts)
    else:
        _print_text(facts)
    return 0
