"""The base of the targets that offer memory and nothing else (``gdb://``, ``elf://``).

Such a link has no handshake and none of the optional parts of ``api.LinkTarget``: ``hello``,
``params``, ``log``, ``status``, ``streams``, ``body`` and ``stats`` are ``None``, and
``capabilities`` is memory access only (read, read-many, masked write). A subclass supplies
the memory access, ``alive`` and ``close``, and may say which regions it has.
"""

from __future__ import annotations

from .api import ByteOrder
from .protocol import Capability, MemRegion


class MemoryOnlyTarget:
    """What a memory-only link does not have, said once; see the module docstring."""

    capabilities = Capability.MEMORY | Capability.READ_MANY | Capability.MASKED_WRITE
    hello = None  # no handshake, no build-id: the caller vouches for the ELF
    params = None
    log = None
    status = None
    streams = None
    body = None
    stats = None

    def __init__(self, byte_order: ByteOrder, address_size: int) -> None:
        if byte_order not in ("little", "big"):
            raise ValueError(f"byte order {byte_order!r}")
        if address_size not in (2, 4, 8):
            raise ValueError(f"address size {address_size}")
        self._byte_order: ByteOrder = byte_order
        self._address_size = address_size

    @property
    def byte_order(self) -> ByteOrder:
        return self._byte_order

    @property
    def address_size(self) -> int:
        return self._address_size

    def mem_regions(self) -> list[MemRegion] | None:
        """``None``: the link cannot tell which memory exists; accesses outside it fail."""
        return None

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> MemoryOnlyTarget:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
