"""gdb as the oracle: every leaf ``workbench vars --json --flat`` lists must sit where gdb says.

For every fixture build (x86-64 DWARF 3/4/5 at -O0/-O2, Cortex-M3 DWARF 4/5, big-endian SuperH
DWARF 3/5) the address, size, bit position and type spelling of every leaf are compared with
gdb's own answer for the same C expression. Leaves without storage must be ones gdb cannot
take the address of either (or that sit at the discarded address 0).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest
from gdb_query import ask, gdb_expression

from workbench.cli import cmd_vars


def run_vars(capsys: pytest.CaptureFixture[str], *argv: str) -> list[dict]:
    parser = argparse.ArgumentParser()
    cmd_vars.register(parser.add_subparsers())
    args = parser.parse_args(["vars", *argv])
    assert args.func(args) == 0
    return json.loads(capsys.readouterr().out)


def ask_gdb(build: Any, leaves: list[dict], tmp_path: Path) -> list[dict]:
    query = []
    for leaf in leaves:
        expr = gdb_expression(leaf["path"])
        item: dict = {"expr": expr}
        if leaf["bit_size"] is not None:
            parent, _, member = expr.rpartition(".")
            item.update(parent=parent, member=member)
        query.append(item)
    return ask(build, query, tmp_path)


def test_every_leaf_agrees_with_gdb(build: Any, capsys, tmp_path: Path) -> None:
    leaves = run_vars(capsys, str(build.elf), "--map", str(build.map), "--json", "--flat",
                      "--no-cache", "--max-elements", "300")
    sizes = {r["name"]: r["size"] for r in run_vars(capsys, str(build.elf), "--json")}
    answers = ask_gdb(build, leaves, tmp_path)
    assert len(answers) == len(leaves)
    compared = 0
    mismatches = []
    for leaf, gdb in zip(leaves, answers, strict=True):
        if leaf["address"] is None:
            # No storage for us: gdb must not know an address either, or only one inside the
            # dead DW_OP_addr 0 object that --gc-sections left behind.
            owner = next(n for n in sorted(sizes, key=len, reverse=True)
                         if leaf["path"] == n or leaf["path"].startswith((n + ".", n + "[")))
            size = sizes[owner] or 0
            if "address" in gdb and gdb["address"] >= size:
                mismatches.append((leaf["path"], "we have no address", gdb))
            continue
        if "candidates" in gdb:
            # A static of an only-inlined function: gdb knows just its ELF symbol's address.
            if leaf["address"] not in gdb["candidates"]:
                mismatches.append((leaf["path"], leaf, gdb))
            continue
        if "error" in gdb:
            mismatches.append((leaf["path"], leaf, gdb))
            continue
        compared += 1
        ours = {k: leaf[k] for k in ("address", "size", "bit_offset", "bit_size", "type")}
        theirs = {k: gdb[k] for k in ("address", "size", "bit_offset", "bit_size", "type")}
        if ours != theirs:
            mismatches.append((leaf["path"], ours, theirs))
    assert not mismatches, mismatches[:10]
    assert compared > 300  # the fixture has far more leaves; a scan that lost them fails here


EXPECTED_NAMES = {
    "g_i8", "g_u64", "g_bool", "g_ldouble", "g_reg", "g_mode", "g_robot", "g_flags", "g_packed",
    "g_matrix", "g_big_array", "g_name", "g_const_table", "g_volatile", "g_int_ptr",
    "g_void_ptr", "g_string_ptr", "g_func_ptr", "g_robot_ptr", "spec_var", "open_table",
    "kitchen.c::dup_static", "other.c::dup_static", "gc_victim", "count_calls::calls",
    "next_ticket::ticket", "linker_var",
}  # fmt: skip


def test_every_variable_is_listed_with_a_unique_name(build: Any, capsys) -> None:
    records = run_vars(capsys, str(build.elf), "--json", "--no-cache")
    names = [r["name"] for r in records]
    assert len(names) == len(set(names))
    assert set(names) >= EXPECTED_NAMES
    by_name = {r["name"]: r for r in records}
    # --gc-sections dropped it; its DWARF address 0 is real flash on the Cortex-M build.
    assert by_name["gc_victim"]["address"] is None
    assert by_name["gc_victim"]["storage"] == "discarded"
    # The defining DIE's complete type wins over the unbounded declaration.
    assert by_name["open_table"]["type"] == "int [5]"
    assert by_name["open_table"]["size"] == 20
    assert by_name["spec_var"]["address"] is not None
    # Declared only (defined by the linker): the address comes from the symbol table.
    assert by_name["linker_var"]["address"] == by_name["g_i32"]["address"]
    assert by_name["g_big_array"]["size"] == 200000
    assert by_name["g_robot"]["section"] == ".data"
    assert by_name["g_func_ptr"]["section"] == ".bss"
