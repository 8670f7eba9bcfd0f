"""The target's time base: its control-cycle counter, or the host's clock when it has none.

Samples and events are stamped in target seconds, ``cycle counter × cycle period``, so that a
stream's records, a poll's reads and a write's event time all lie on one axis, whatever the
link's latency. ``TargetClock`` finds the firmware's counter variable (``CYCLE_COUNTER_PATH``)
through the ELF: a poll plan reads it in the same READ_MANY as the polled variables
(``want``/``stamp``), and ``cycle`` reads it alone, or asks STATUS for it when the ELF has no
such variable but the firmware reports status. Without either it falls back to the host's
monotonic clock since the clock was made, and ``counts_cycles`` says so.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Hashable, Mapping

from firmware_bridge.api import LinkTarget
from workbench.introspect.program import IntrospectError

from .channels import ChannelDecoder, NotPlottable
from .planner import Want
from .session import Session

CYCLE_COUNTER_PATH = "sched_stats.cycle_counter"
CYCLE_KEY: Hashable = ("__cycle__",)  # the counter's key in a poll plan (no C path is a tuple)
DEFAULT_CYCLE_PERIOD_S = 0.01  # for a target without a handshake (a GDB server)


def cycle_period_s(target: LinkTarget) -> float:
    """The control-cycle period the target's HELLO reports (10 ms without a handshake)."""
    hello = target.hello
    return hello.cycle_period_us / 1e6 if hello is not None else DEFAULT_CYCLE_PERIOD_S


class TargetClock:
    """The firmware's cycle counter as a clock; see the module docstring."""

    def __init__(self, target: LinkTarget, session: Session | None, *,
                 use_status: bool = True) -> None:
        self.target = target
        self.period_s = cycle_period_s(target)
        self.decoder: ChannelDecoder | None = None
        self.address = 0
        self.order = "little"
        self.status = use_status and target.status is not None
        if session is not None:
            self.order = session.codec.byte_order
            with contextlib.suppress(IntrospectError, NotPlottable):
                node = session.program.resolve(CYCLE_COUNTER_PATH)
                if node.address is not None:
                    self.decoder = ChannelDecoder.for_node(node, session.codec)
                    self.address = node.address + session.bias
        self._t0 = time.monotonic()

    @property
    def counts_cycles(self) -> bool:
        """True when ``cycle`` reads the firmware's counter (else the host clock stands in)."""
        return self.decoder is not None or self.status

    @property
    def in_reads(self) -> bool:
        """True when a poll plan can carry the counter (the ELF has the variable)."""
        return self.decoder is not None

    def want(self) -> Want | None:
        """The counter's bytes for a poll plan, or None (then ``stamp`` uses the host)."""
        if self.decoder is None:
            return None
        return Want(CYCLE_KEY, self.address, self.decoder.length)

    def stamp(self, data: Mapping[Hashable, bytes]) -> float:
        """A poll's time from its result: the counter it read, or the host clock."""
        if self.decoder is None:
            return self.host_s()
        return self.decoder.decode_bytes(data[CYCLE_KEY], self.order) * self.period_s

    def cycle(self) -> int | None:
        """The counter now (one request), or None without one."""
        if self.decoder is not None:
            raw = self.target.read_memory(self.address, self.decoder.length)
            return int(self.decoder.decode_bytes(raw, self.order))
        if self.status and self.target.status is not None:
            return int(self.target.status.get().cycle_counter)
        return None

    def now_s(self) -> float:
        cycle = self.cycle()
        return cycle * self.period_s if cycle is not None else self.host_s()

    def host_s(self) -> float:
        return time.monotonic() - self._t0
