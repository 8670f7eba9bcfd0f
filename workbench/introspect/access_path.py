"""Parsing of C access paths such as ``g_robot.legs[1].kd``, ``p->next->x``, ``(*p).x`` and ``*p``.

A path becomes a flat list of steps applied left to right to the variable it starts from:
``member``, ``index``, ``arrow`` (``->``, a pointer followed then a member) and ``deref``
(unary ``*``). C's precedence holds: ``*p.x`` is ``*(p.x)``, so a prefix ``*`` becomes a
``deref`` after the postfix chain it applies to, and parentheses group. Variable names may
themselves contain ``.`` and ``::`` (``kitchen.c::dup_static``, ``count_calls::calls``), so the
parser asks the caller which prefixes name a variable and takes the longest one. Errors are
``AccessPathError`` with the position that did not parse.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import NamedTuple


class AccessPathError(ValueError):
    """The text is not an access path this parser understands."""


class Step(NamedTuple):
    op: str  # "var", "member", "arrow", "index", "deref"
    name: str = ""  # variable or member name
    index: int = 0


_IDENT = re.compile(r"[A-Za-z_]\w*")
# A member name: an identifier, or the vtable pointer gcc calls ``_vptr.Base`` (clang
# ``_vptr$Base``).
_MEMBER = re.compile(r"_vptr[.$][A-Za-z_]\w*|[A-Za-z_]\w*")
_INDEX = re.compile(r"\[\s*(-?(?:0[xX][0-9a-fA-F]+|0[bB][01]+|\d+))\s*\]")
_NAME_END = re.compile(r"\.|\[|->|\)|\s|$")


def parse(text: str, is_variable: Callable[[str], bool]) -> list[Step]:
    """The steps of ``text``; the first one is always the ``var`` step."""
    parser = _Parser(text, is_variable)
    steps = parser.unary()
    parser.skip_space()
    if parser.pos != len(text):
        raise AccessPathError(f"cannot parse access path {text!r} at {text[parser.pos:]!r}")
    return steps


def uses_pointers(steps: list[Step]) -> bool:
    return any(step.op in ("arrow", "deref") for step in steps)


class _Parser:
    def __init__(self, text: str, is_variable: Callable[[str], bool]) -> None:
        self.text = text
        self.pos = 0
        self.is_variable = is_variable

    def skip_space(self) -> None:
        while self.pos < len(self.text) and self.text[self.pos].isspace():
            self.pos += 1

    def unary(self) -> list[Step]:
        self.skip_space()
        if self.text.startswith("*", self.pos):
            self.pos += 1
            return [*self.unary(), Step("deref")]
        return self.postfix()

    def postfix(self) -> list[Step]:
        steps = self.primary()
        while True:
            self.skip_space()
            rest = self.text[self.pos :]
            if rest.startswith("->") or rest.startswith("."):
                op = "arrow" if rest.startswith("->") else "member"
                self.pos += 2 if op == "arrow" else 1
                self.skip_space()
                match = _MEMBER.match(self.text, self.pos)
                if match is None:
                    raise AccessPathError(f"a member name must follow {op!r} in {self.text!r}")
                steps.append(Step(op, match.group(0)))
                self.pos = match.end()
            elif rest.startswith("["):
                match = _INDEX.match(self.text, self.pos)
                if match is None:
                    raise AccessPathError(f"bad index in {self.text!r} at {rest!r}")
                steps.append(Step("index", index=int(match.group(1).replace("_", ""), 0)))
                self.pos = match.end()
            else:
                return steps

    def primary(self) -> list[Step]:
        self.skip_space()
        # C++ names may begin with a parenthesis, "(anonymous namespace)::x": a name first.
        if self.text.startswith("(", self.pos) and self._names_a_variable():
            return [Step("var", self.variable_name())]
        if self.text.startswith("(", self.pos):
            self.pos += 1
            steps = self.unary()
            self.skip_space()
            if not self.text.startswith(")", self.pos):
                raise AccessPathError(f"missing ')' in {self.text!r}")
            self.pos += 1
            return steps
        return [Step("var", self.variable_name())]

    def _names_a_variable(self) -> bool:
        start = self.pos
        return any(self.is_variable(self.text[start:end]) for end in _candidate_ends(self.text,
                                                                                     start))

    def variable_name(self) -> str:
        """The longest prefix from here that names a variable and ends where a name may end."""
        start = self.pos
        best = None
        for end in _candidate_ends(self.text, start):
            if self.is_variable(self.text[start:end]):
                best = end
        if best is None:
            head = _IDENT.match(self.text, start)
            raise AccessPathError(
                f"no variable named {head.group(0) if head else self.text[start:]!r}"
            )
        self.pos = best
        return self.text[start:best]


def _candidate_ends(text: str, start: int) -> list[int]:
    ends = [m.start() for m in _NAME_END.finditer(text, start) if m.start() > start]
    return sorted(set(ends))
