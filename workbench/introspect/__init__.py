"""Qt-free introspection of firmware images: every static variable from ELF/DWARF and the GNU ld
map file, their types, and typed values (see ``program``; ``dwarf_scan`` is the fast scanner
behind it, ``values`` and ``leaf_values`` decode and format). Reading them on a target is the
business of ``workbench.acquire``."""
