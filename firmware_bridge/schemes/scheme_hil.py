"""``hil://[?elf=PATH][&seed=N][&shift=N]``: the Cortex-M build in lockstep with the body.

The port (``firmware_bridge.hil.port``, which documents the options) starts QEMU on the
humanoid's Cortex-M image in virtual-time lockstep with a fresh MuJoCo body and carries the
board's PC UART. The target it gives names the image's ELF and map and offers the body as
``body`` (a ``HilRobot``), as ``sim://`` offers its ``SimRobot``; closing the target stops the
board. A request waits at least ``MIN_TIMEOUT_S`` for its reply: the board runs at a few
hundredths of real time here, so a reply due after a few milliseconds of board time can take a
second of wall time, and a link given up for a late reply would start a new board and body.
"""

from __future__ import annotations

import dataclasses

from ..hil.port import Serial as HilPort
from ..target import READER_POLL_S, Target
from . import OpenOptions
from .ports import open_port_target

MIN_TIMEOUT_S = 10.0


def open(url: str, options: OpenOptions) -> Target:
    options = dataclasses.replace(options, timeout=max(options.timeout, MIN_TIMEOUT_S))
    port = HilPort(url, baudrate=options.baudrate, timeout=READER_POLL_S)
    # Taken from the raw port: a wrapper (wrap_port) need not forward them.
    return open_port_target(url, options, port=port, body=port.robot, elf_path=port.elf_path,
                            map_path=port.map_path)
