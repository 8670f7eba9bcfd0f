"""Search of a program's objects at any depth: ``kp`` finds ``balance_state.pid[0].kp``.

``search`` is a generator over the nodes (variables, members, elements) whose path matches a
pattern, in variable order and depth first, so a caller can show the first hits at once and stop
whenever it likes. It never builds the whole node tree: whether a type can contain a match at all
is decided once per type (members' names and element types, memoised by type), so the thousands
of elements of an array of structs without a matching member are never visited, and a variable
whose type holds no match costs one type lookup. Pointers are not followed (that needs a target).

A pattern without glob characters matches the last component of a path (the variable's name, a
member's name, an element's ``[i]``) as a case-insensitive substring, or the whole path if it
contains ``.``, ``[``, ``->`` or ``::``; a glob (``*?[``) matches the whole path case-sensitively,
as ``fnmatch`` does.
"""

from __future__ import annotations

import fnmatch
import re
from collections.abc import Callable, Iterator

from .program import IntrospectError, Node, Program
from .types import CType

Matcher = Callable[[str], bool]

_GLOB = re.compile(r"[*?]|\[(?!\d+\])")  # "[3]" is an index, "[ab]" a glob class
_LAST = re.compile(r"(?:\[\d+\]|[^.\[\]]+)$")


def is_path_pattern(pattern: str) -> bool:
    """Whether ``pattern`` is matched against whole paths (not only last components)."""
    text = pattern.strip()
    return bool(_GLOB.search(text)) or any(sep in text for sep in (".", "[", "->", "::"))


def matcher(pattern: str) -> tuple[Matcher, Matcher]:
    """Tests on a whole path and on a path's last component; a match is either one true."""
    text = pattern.strip()
    if _GLOB.search(text):
        return (lambda path: fnmatch.fnmatchcase(path, text)), (lambda _last: False)
    needle = text.lower()
    if is_path_pattern(text):
        return (lambda path: needle in path.lower()), (lambda _last: False)
    return (lambda _path: False), (lambda last: needle in last.lower())


def last_component(path: str) -> str:
    found = _LAST.search(path)
    return found.group(0) if found else path


def search(
    program: Program,
    pattern: str,
    max_elements: int = 256,
    descend_into_matches: bool = True,
    between_variables: bool = False,
) -> Iterator[Node | None]:
    """Every node whose path matches ``pattern``, lazily; see the module docstring.

    ``max_elements`` bounds the elements searched per array (as ``Program.children`` does);
    without ``descend_into_matches`` the parts of a matching node are not searched (a caller
    that lists a match's leaves would otherwise list them twice). With ``between_variables``
    it also yields ``None`` before each variable, so that a caller sharing its thread (the
    window's tree) can stop on time even where no match comes for thousands of variables.
    """
    if not pattern.strip():
        return
    whole, last = matcher(pattern)
    by_path = is_path_pattern(pattern)
    memo: dict[int, bool] = {}

    def hit(path: str) -> bool:
        return whole(path) or last(last_component(path))

    def may_contain(ctype: CType, depth: int = 0) -> bool:
        """Whether any part of an object of this type can have a matching last component."""
        if by_path:
            return True  # whole-path patterns depend on the path, not only on the type
        stripped = ctype.strip()
        if stripped.kind not in ("struct", "union", "array") or depth > 64:
            return False
        known = memo.get(id(stripped))
        if known is not None:
            return known
        memo[id(stripped)] = False  # a cycle (only through pointers, never followed) ends here
        try:
            program.complete(stripped)
        except IntrospectError:
            return False  # damaged member DIEs: nothing to find in there
        if stripped.kind == "array":
            element = stripped.target
            # Element names "[i]" match a pattern only if it is made of digits and brackets.
            result = element is not None and (may_contain(element, depth + 1) or any(
                ch.isdigit() for ch in pattern))
        else:
            result = any(
                (m.name is not None and not m.is_base and last(m.name))
                or may_contain(m.type, depth + 1)
                for m in stripped.members
            )
        memo[id(stripped)] = result
        return result

    for var in program.variables:
        if between_variables:
            yield None  # a point where a caller that shares its thread may stop for a while
        matched_var = hit(var.name)
        try:
            node = program.node(var)
        except IntrospectError:  # a damaged type: the variable can still match by name
            if matched_var:
                yield Node(var.name, var.address, CType("void"), var)
            continue
        if matched_var:
            yield node
            if not descend_into_matches:
                continue
        if not may_contain(node.type):
            continue
        stack = list(reversed(_children(program, node, max_elements)))
        while stack:
            current = stack.pop()
            matched = hit(current.path) and not current.member_prefix
            if matched:
                yield current
                if not descend_into_matches:
                    continue
            if may_contain(current.type):
                stack.extend(reversed(_children(program, current, max_elements)))


def _children(program: Program, node: Node, max_elements: int) -> list[Node]:
    try:
        return program.children(node, max_elements)
    except IntrospectError:
        return []  # a damaged part is skipped; the search goes on
