"""``elf://PATH``: an ELF image as an offline, memory-only target (``elf_target.ElfTarget``).

``elf:///abs/path.elf`` and ``elf://relative/path.elf`` both work; ``OpenOptions.map_path`` is
the linker map of the same build.
"""

from __future__ import annotations

from ..elf_target import ElfTarget
from ..errors import LinkError
from . import OpenOptions


def open(url: str, options: OpenOptions) -> ElfTarget:
    path = url.split("://", 1)[1]
    if not path:
        raise LinkError(f"cannot open {url}: elf:// needs a path, e.g. elf:///path/to/firmware.elf")
    return ElfTarget(path, map_path=options.map_path)
