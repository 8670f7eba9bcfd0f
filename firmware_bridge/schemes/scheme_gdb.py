"""``gdb://HOST:PORT[?halt=0|1]``: memory through a GDB server (``gdbremote``), nothing else.

A GDB server tells neither byte order nor address size: they come from ``OpenOptions.elf`` when
given (little-endian, 4 bytes otherwise). Requests wait at least 2 s, since a stub halting the
target before it answers is slower than a firmware.
"""

from __future__ import annotations

from ..gdbremote import GdbRemoteTarget, open_gdb_target
from . import OpenOptions

MIN_TIMEOUT_S = 2.0


def open(url: str, options: OpenOptions) -> GdbRemoteTarget:
    target = open_gdb_target(url, timeout=max(options.timeout, MIN_TIMEOUT_S), elf=options.elf)
    if options.map_path is not None:  # else the map next to the ELF, if there is one
        target.map_path = options.map_path
    return target
