"""The memory-target interface shared by every way of reaching a firmware image.

A live target over the PC protocol, the in-process simulated robot and an offline ``elf://``
image all offer the same small surface, so that introspection, the watch list and the plots
never care which one they hold. Addresses here are the target's own run-time addresses;
turning ELF addresses into them (the load bias) is the caller's business.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, Protocol, runtime_checkable

ByteOrder = Literal["little", "big"]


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
