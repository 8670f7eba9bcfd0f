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
from dataclasses import dataclass

from .program import IntrospectError, Program
from .search import search

_SEPARATORS = (".", "->", "[")


@dataclass(frozen=True)
class Completion:
    """The paths offered for a text, and whether the deep search was run to its end."""

    paths: list[str]
    # False when the time budget ended the deep search: asking again (with the program's
    # caches now warm) can find more.
    finished: bool = True


def completions(program: Program, text: str, limit: int = 50,
                budget_s: float = 0.05, max_elements: int = 64) -> list[str]:
    """Up to ``limit`` paths that complete ``text`` (case-insensitive), best first."""
    return complete(program, text, limit, budget_s, max_elements).paths


def complete(program: Program, text: str, limit: int = 50,
             budget_s: float = 0.05, max_elements: int = 64) -> Completion:
    """:func:`completions`, saying also whether the budget cut the deep search short."""
    typed = text.strip()
    if not typed:
        return Completion([])
    cut = max(typed.rfind(separator) for separator in _SEPARATORS)
    if cut > 0:
        parts = _parts_of(program, typed[:cut], typed, limit, max_elements)
        if parts:
            return Completion(parts)
    needle = typed.lower()
    found = [v.name for v in program.variables if needle in v.name.lower()]
    found.sort(key=lambda name: (not name.lower().startswith(needle), name.lower()))
    found = found[:limit]
    seen = set(found)
    # CPU time of this thread, not wall time: beside other work the same search still finishes,
    # where a wall-clock budget would cut the list short whenever the machine is busy.
    deadline = time.thread_time() + budget_s
    for node in search(program, typed, max_elements, descend_into_matches=False):
        if len(found) >= limit:
            break
        if time.thread_time() > deadline:
            return Completion(found, finished=False)
        if node.path not in seen:
            seen.add(node.path)
            found.append(node.path)
    return Completion(found)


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
