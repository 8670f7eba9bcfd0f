"""The access-path parser: C precedence of unary ``*`` against ``.``, ``->`` and ``[]``,
parentheses, names containing ``.`` and ``::``, and clear errors for what does not parse."""

from __future__ import annotations

import pytest

from workbench.introspect.access_path import AccessPathError, Step, parse

NAMES = {"p", "q", "a", "kitchen.c::dup", "count_calls::calls", "kitchen"}


def steps(text: str) -> list[Step]:
    return parse(text, NAMES.__contains__)


def test_precedence_follows_c() -> None:
    assert steps("*p.x") == [Step("var", "p"), Step("member", "x"), Step("deref")]
    assert steps("(*p).x") == [Step("var", "p"), Step("deref"), Step("member", "x")]
    assert steps("*p[2]") == [Step("var", "p"), Step("index", index=2), Step("deref")]
    assert steps("**p") == [Step("var", "p"), Step("deref"), Step("deref")]
    assert steps("p->x->y[0x10]") == [Step("var", "p"), Step("arrow", "x"),
                                      Step("arrow", "y"), Step("index", index=16)]
    assert steps(" ( * ( p ) ) . x ") == [Step("var", "p"), Step("deref"), Step("member", "x")]
    assert steps("p[-1]") == [Step("var", "p"), Step("index", index=-1)]


def test_names_with_dots_and_scopes_take_the_longest_match() -> None:
    assert steps("kitchen.c::dup.x") == [Step("var", "kitchen.c::dup"), Step("member", "x")]
    assert steps("count_calls::calls") == [Step("var", "count_calls::calls")]
    assert steps("kitchen.field") == [Step("var", "kitchen"), Step("member", "field")]


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("nope", "no variable named 'nope'"),
        ("p->", "member name must follow"),
        ("p.[1]", "member name must follow"),
        ("(*p", r"missing '\)'"),
        ("p[x]", "bad index"),
        ("p)", "cannot parse"),
        ("", "no variable named"),
    ],
)
def test_errors(text: str, why: str) -> None:
    with pytest.raises(AccessPathError, match=why):
        steps(text)
