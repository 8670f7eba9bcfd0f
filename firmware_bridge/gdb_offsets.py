"""Where a GDB server's process was loaded: the load bias of a position-independent program.

A bare-metal stub (QEMU's gdbstub, OpenOCD, pyOCD) runs the firmware at its link addresses,
but ``gdbserver`` serving a host process runs a PIE executable wherever the loader put it. The
server does not say so in ``qOffsets`` (Linux gdbserver answers it only on no-MMU systems);
it does hand out the process's auxiliary vector (``qXfer:auxv:read``), whose ``AT_ENTRY`` is
the run-time entry point. The bias is that minus the ELF header's ``e_entry``, the same sum
gdb itself makes. A server that offers no auxiliary vector runs the image unrelocated: 0.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from .errors import LinkError, ProtocolError

AT_NULL = 0
AT_ENTRY = 9
AUXV_FEATURE = b"qXfer:auxv:read+"
AUXV_CHUNK = 0xFFF
MAX_AUXV_BYTES = 1 << 16  # a real vector is a few hundred bytes; a stub that never ends is not


class _Server(Protocol):
    features: set[bytes]
    url: str
    byte_order: str
    address_size: int

    def query(self, request: bytes) -> bytes: ...


def read_auxv(server: _Server) -> bytes:
    """The raw auxiliary vector, read in ``qXfer`` chunks (``m`` = more follows, ``l`` = last)."""
    data = bytearray()
    while len(data) < MAX_AUXV_BYTES:
        reply = server.query(b"qXfer:auxv:read::%x,%x" % (len(data), AUXV_CHUNK))
        if reply[:1] not in (b"m", b"l"):
            raise ProtocolError(f"{server.url}: bad qXfer:auxv reply {reply[:16]!r}")
        data += reply[1:]
        if reply[:1] == b"l" or len(reply) == 1:
            return bytes(data)
    raise ProtocolError(f"{server.url}: auxiliary vector longer than {MAX_AUXV_BYTES} bytes")


def entry_from_auxv(auxv: bytes, word: int, byte_order: str) -> int | None:
    """``AT_ENTRY``'s value in a vector of (type, value) words, or ``None`` if it has none."""
    for start in range(0, len(auxv) - 2 * word + 1, 2 * word):
        kind = int.from_bytes(auxv[start : start + word], byte_order)  # type: ignore[arg-type]
        if kind == AT_NULL:
            break
        if kind == AT_ENTRY:
            return int.from_bytes(auxv[start + word : start + 2 * word], byte_order)  # type: ignore[arg-type]
    return None


def elf_entry(path: str | Path) -> int:
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile

    try:
        with open(path, "rb") as stream:
            return int(ELFFile(stream).header["e_entry"])
    except (OSError, ELFError) as exc:
        raise LinkError(f"cannot read ELF {path}: {exc}") from exc


def load_bias(server: _Server, elf: str | Path) -> int:
    """Run-time minus link-time address of ``elf``'s image on ``server`` (0 when unrelocated)."""
    if AUXV_FEATURE not in server.features:
        return 0
    entry = entry_from_auxv(read_auxv(server), server.address_size, server.byte_order)
    if entry is None:
        return 0
    return entry - elf_entry(elf)
