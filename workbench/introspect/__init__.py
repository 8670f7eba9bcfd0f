"""Qt-free introspection of firmware images: every static variable from ELF/DWARF and the GNU ld
map file, typed values, and reads and writes by C access path on a target (see ``program``,
``access`` and ``elf_target``; ``dwarf_scan`` is the fast scanner behind them)."""
