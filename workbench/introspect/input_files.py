"""Opening the files a user names (ELF, map file) so that no kind of file can hang or exhaust us.

A FIFO, a character device or a socket given as an ELF or map file would block the open (a
FIFO without a writer) or never end (``/dev/zero``), so every input is opened without blocking,
checked with ``fstat`` to be a regular file, and read with a size limit where it is read whole
(the map file; the ELF is memory-mapped, which reads only the pages used). Every refusal is an
``InputFileError`` whose message names the file and says what is wrong, in one line.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

# A GNU ld map file of even a large firmware is a few MiB; one far bigger is not a map file.
MAX_MAP_FILE_BYTES = 256 * 1024 * 1024

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISDIR, "a directory"),
)


class InputFileError(Exception):
    """A named input file cannot be used; the message names it and says why."""


def describe_kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def open_regular(path: str | Path, what: str = "") -> int:
    """A read-only descriptor of ``path``, which must be a regular file (``InputFileError``).

    ``O_NONBLOCK`` keeps the open of a FIFO without a writer from blocking; it changes nothing
    for a regular file. ``what`` ("map file") goes before the name in messages. The caller
    closes the descriptor.
    """
    label = f"{what} {path}" if what else str(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise InputFileError(f"cannot read {label}: it is a directory") from None
        raise InputFileError(f"cannot read {label}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
    except OSError as exc:
        os.close(fd)
        raise InputFileError(f"cannot read {label}: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise InputFileError(
            f"cannot read {label}: it is {describe_kind(mode)}, not a regular file"
        )
    return fd


def read_bounded(path: str | Path, limit: int, what: str = "file") -> bytes:
    """The whole of regular file ``path``; ``InputFileError`` if it is larger than ``limit``."""
    fd = open_regular(path, what)
    try:
        size = os.fstat(fd).st_size
        if size > limit:
            raise InputFileError(
                f"{what} {path} is {size / 2**20:.1f} MiB, more than the "
                f"{limit / 2**20:.0f} MiB a {what} can sensibly be; refusing to read it"
            )
        chunks: list[bytes] = []
        total = 0
        # Read to the limit, not to st_size: a file that grows while it is read stays bounded.
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise InputFileError(f"{what} {path} grew past {limit / 2**20:.0f} MiB while "
                                 "being read; refusing it")
        return b"".join(chunks)
    except OSError as exc:
        raise InputFileError(f"cannot read {what} {path}: {exc.strerror}") from None
    finally:
        os.close(fd)
