"""Completions of a path being typed: the parts after a ``.``, ``->`` or ``[``, or matches at
any depth of a plain word.

``balance_state.pid[0].`` completes to that element's members; ``kp`` to every variable,
member or element whose last component contains ``kp`` (``balance_state.pid[0].kp``), top-level
variables first. The deep search is the lazy ``introspect.search`` bounded by a count and a
time budget, so a completion list is ready within a keystroke on a program of tens of
thousands of variables.
"""

from __future__ import annotations

import time

from .program import IntrospectError, Program
from .search import search

_SEPARATORS = (".", "->", "[")


def completions(program: Program, text: str, limit: int = 50,
                budget_s: float = 0.05, max_elements: int = 64) -> list[str]:
    """Up to ``limit`` paths that complete ``text`` (case-insensitive), best first."""
    typed = text.strip()
    if not typed:
        return []
    cut = max(typed.rfind(separator) for separator in _SEPARATORS)
    if cut > 0:
        parts = _parts_of(program, typed[:cut], typed, limit, max_elements)
        if parts:
            return parts
    needle = typed.lower()
    found = [v.name for v in program.variables if needle in v.name.lower()]
    found.sort(key=lambda name: (not name.lower().startswith(needle), name.lower()))
    found = found[:limit]
    seen = set(found)
    deadline = time.monotonic() + budget_s
    for node in search(program, typed, max_elements, descend_into_matches=False):
        if len(found) >= limit or time.monotonic() > deadline:
            break
        if node.path not in seen:
            seen.add(node.path)
            found.append(node.path)
    return found


def _parts_of(program: Program, prefix: str, typed: str, limit: int,
              max_elements: int) -> list[str]:
    """The members or elements of the object at ``prefix`` whose path starts as typed."""
    try:
        node = program.resolve(prefix)
        children = program.children(node, max_elements)
    except IntrospectError:
        return []  # not a path (yet): the deep search answers instead
    needle = typed.lower()
    return [child.path for child in children if child.path.lower().startswith(needle)][:limit]
