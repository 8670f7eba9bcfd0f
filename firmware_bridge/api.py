"""The typed target interface: what every link to a firmware offers, and its optional parts.

A live target over the PC protocol, the in-process simulated robot, a GDB server and an
offline ``elf://`` image all offer ``MemoryTarget`` (typed memory access), and every opened
link is a ``LinkTarget``: memory plus its URL, ``capabilities``, the handshake (``hello``,
``None`` where there is none), the ELF and map it names, ``alive``, ``stats`` and ``close``.
What a link may lack is a part that is ``None`` there: ``params`` (``Parameters``), ``log``
(``LogControl``), ``status`` (``StatusControl``), ``streams`` (``Streams``) and ``body``
(the simulated robot behind ``sim://``). ``capabilities`` says the same in flags, so a caller
asks the target instead of guessing from the URL. Addresses are the target's own run-time
addresses; turning ELF addresses into them (the load bias) is the caller's business.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

if TYPE_CHECKING:  # only for annotations: these modules import this one
    from .engine import LinkStats
    from .messages import Subscription
    from .params import ParamInfo
    from .protocol import (
        Capability,
        Hello,
        LogLevel,
        LogMessage,
        MemRegion,
        StatusRecord,
    )
    from .sim.robot import SimRobot
    from .stream import Streamer, StreamLimits

ByteOrder = Literal["little", "big"]
ParamKey = int | str
ParamScalar = bool | int | float


@runtime_checkable
class MemoryTarget(Protocol):
    """What every target offers for typed memory access."""

    @property
    def byte_order(self) -> ByteOrder: ...

    @property
    def address_size(self) -> int: ...

    @property
    def max_payload(self) -> int:
        """Largest data block one request may carry (bytes)."""
        ...

    def read_memory(self, address: int, length: int) -> bytes: ...

    def write_memory(self, address: int, data: bytes) -> None: ...

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        """Read several ``(address, length)`` ranges in one request, in order."""
        ...

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        """Atomically replace the bits set in ``mask`` (target byte order); return the result."""
        ...


class Parameters(Protocol):
    """The firmware's parameter table (PARAM_* requests)."""

    def count(self) -> int: ...

    def info(self, key: ParamKey) -> ParamInfo: ...

    def list(self) -> list[ParamInfo]: ...

    def get(self, key: ParamKey) -> ParamScalar: ...

    def set(self, key: ParamKey, value: ParamScalar) -> ParamScalar: ...

    def save(self) -> None: ...

    def load(self) -> None: ...

    def defaults(self) -> None: ...


class LogControl(Protocol):
    """The firmware's log: its level and the LOG messages."""

    def set_level(self, level: LogLevel | int | str) -> None: ...

    def subscribe(self, callback: Callable[[LogMessage], None] | None = None, *,
                  maxsize: int = 10_000) -> Subscription: ...


class StatusControl(Protocol):
    """The firmware's STATUS record: on request, periodically, and the last one seen."""

    @property
    def last(self) -> StatusRecord | None: ...

    def get(self) -> StatusRecord: ...

    def set_period(self, period_ms: int) -> int: ...

    def subscribe(self, callback: Callable[[StatusRecord], None] | None = None, *,
                  maxsize: int = 10_000) -> Subscription: ...


class Streams(Protocol):
    """Target-side streaming: the firmware's limits and streamers of one's own."""

    def info(self) -> StreamLimits: ...

    def open(self) -> Streamer: ...


@runtime_checkable
class LinkTarget(MemoryTarget, Protocol):
    """What an opened link offers (``firmware_bridge.schemes.open_target``'s result)."""

    url: str
    elf_path: Path | None  # the ELF the target names itself (sim://, elf://), else None
    map_path: Path | None

    @property
    def capabilities(self) -> Capability: ...

    @property
    def hello(self) -> Hello | None:
        """The handshake; ``None`` for a memory-only link (gdb://, elf://)."""
        ...

    @property
    def params(self) -> Parameters | None: ...

    @property
    def log(self) -> LogControl | None: ...

    @property
    def status(self) -> StatusControl | None: ...

    @property
    def streams(self) -> Streams | None: ...

    @property
    def body(self) -> SimRobot | None:
        """The simulated body the link runs (sim://), else ``None``."""
        ...

    @property
    def alive(self) -> bool: ...

    @property
    def stats(self) -> LinkStats | None:
        """Frame counters and round-trip times; ``None`` where the link keeps none."""
        ...

    def mem_regions(self) -> list[MemRegion] | None:
        """The memory the target lets us touch, or ``None`` if it cannot tell."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> LinkTarget: ...

    def __exit__(self, *exc: object) -> None: ...
