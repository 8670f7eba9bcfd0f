"""Where a controller's live P, I, D terms and output are, by a naming convention on the ELF.

Parameters do not carry addresses, so the terms are found in the program's debug info: the
controller ``M.G`` (module ``M``, group ``G``) keeps its state in element ``k`` of the array
``M_state.pid``, where ``k`` is the value of the enumerator ``M_G`` in upper case; the element
has members ``p``, ``i``, ``d`` and ``output``. ``balance.ankle_pitch`` is thus
``balance_state.pid[BALANCE_ANKLE_PITCH]``. A single controller may instead keep a global
``M_G_pid`` with the same members. Controllers that follow neither are still tunable; only
their terms are not recorded. ``docs/tuning.md`` states the convention for firmware authors.
"""

from __future__ import annotations

import functools
from pathlib import Path

from elftools.elf.elffile import ELFFile

from workbench.introspect.program import IntrospectError, Program

TERM_MEMBERS = ("p", "i", "d", "output")


@functools.lru_cache(maxsize=8)
def _enumerators(path: str, mtime_ns: int) -> dict[str, int]:
    del mtime_ns  # part of the cache key only: a rebuilt ELF is read again
    found: dict[str, int] = {}
    with open(path, "rb") as f:
        elf = ELFFile(f)
        if not elf.has_dwarf_info():
            return found
        for cu in elf.get_dwarf_info().iter_CUs():
            for die in cu.iter_DIEs():
                if die.tag == "DW_TAG_enumerator" and "DW_AT_name" in die.attributes:
                    name = die.attributes["DW_AT_name"].value.decode(errors="replace")
                    found.setdefault(name, int(die.attributes["DW_AT_const_value"].value))
    return found


def enumerators(path: str | Path) -> dict[str, int]:
    """Every enumerator of the ELF's debug info, by name (first definition wins)."""
    p = Path(path)
    return _enumerators(str(p), p.stat().st_mtime_ns)


def state_path(program: Program, controller: str) -> str | None:
    """The C path of the controller's state struct, or None when the convention finds none."""
    if "." not in controller:
        return None
    module, group = controller.rsplit(".", 1)
    module_c = module.replace(".", "_")
    candidates = []
    index = enumerators(program.path).get(f"{module_c}_{group}".upper())
    if index is not None:
        candidates.append(f"{module_c}_state.pid[{index}]")
    candidates.append(f"{module_c}_{group}_pid")
    for path in candidates:
        try:
            node = program.resolve(path)
            if all(_has_member(program, path, m) for m in TERM_MEMBERS) and node.address:
                return path
        except IntrospectError:
            continue
    return None


def _has_member(program: Program, base: str, member: str) -> bool:
    try:
        program.resolve(f"{base}.{member}")
    except IntrospectError:
        return False
    return True


def term_paths(program: Program, controller: str) -> dict[str, str]:
    """``{"p": "balance_state.pid[0].p", ...}`` for the controller, empty when not found."""
    base = state_path(program, controller)
    return {} if base is None else {m: f"{base}.{m}" for m in TERM_MEMBERS}
