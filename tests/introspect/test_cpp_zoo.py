"""The C++ fixture zoo against gdb: names, storage, layout and values of every leaf.

For every C++ build (g++ and clang++ on x86-64 with DWARF 2, 4 and 5; arm-none-eabi-g++ for a
Cortex-M3; big-endian SuperH g++) the address, size, bit position and type spelling of every
leaf ``workbench vars --json --flat`` lists must be what gdb says for the same expression, and
every scalar read from the image through ``elf://`` must equal gdb's own reading of the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from cpp_builds import CPP_BUILD_NAMES, get_cpp_build
from gdb_query import ask
from test_gdb_oracle import run_vars

from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.program import Program


@pytest.fixture(params=CPP_BUILD_NAMES)
def cpp_build(request: pytest.FixtureRequest, build_dir: Path) -> Any:
    return get_cpp_build(request.param, build_dir)


def gdb_variable(name: str) -> str:
    """Our C++ variable names in gdb's spelling (quoted where gdb's parser needs it)."""
    head, sep, rest = name.partition(".cpp::")
    if sep:  # file-qualified: 'zoo2.cpp'::'(anonymous namespace)::hidden'
        return f"'{head}.cpp'::'{rest}'"
    if ")::" in name:  # a function static, 'file2func1(int)'::var, or an anonymous namespace
        scope, _, var = name.rpartition("::")
        return f"'{name}'" if scope.startswith("(anonymous") else f"'{scope}'::{var}"
    return name


def gdb_query(leaves: list[dict], names: list[str]) -> list[dict]:
    query = []
    for leaf in leaves:
        owner = next(n for n in sorted(names, key=len, reverse=True)
                     if leaf["path"] == n or leaf["path"].startswith((n + ".", n + "[")))
        expr = gdb_variable(owner) + leaf["path"][len(owner):]
        item: dict = {"expr": expr, "value": True}
        rest = leaf["path"][len(owner):]
        vptr = rest.find("._vptr")
        member = rest[vptr + 1:] if vptr >= 0 else rest.rpartition(".")[2]
        if leaf["bit_size"] is not None or vptr >= 0:
            # gdb parses neither a bitfield's position nor ``_vptr.Shape``: ask the container.
            parent = expr[: len(expr) - len(member) - 1]
            item.update(parent=parent, member=member)
        query.append(item)
    return query


EXPECTED = {
    "ns::plain", "ns::inner::var", "ns::inner::table", "ns::origin", "ns::inner::second",
    "zoo.cpp::(anonymous namespace)::hidden", "zoo2.cpp::(anonymous namespace)::hidden",
    "(anonymous namespace)::local_obj", "Flags::instances", "Robot::count", "Robot::limit",
    "Holder<int>::made", "Holder<double>::made", "int_holder", "short_holder", "g_mode",
    "g_plain", "g_bool", "g_single", "g_multi", "g_flags", "g_square", "g_robot", "g_target",
    "g_ref", "g_cref", "file2func1(int)::var", "file2func1(double)::var",
    "Robot::step(int)::calls", "Robot::step(double)::calls", "g_open", "periph_reg",
}  # fmt: skip


def test_cpp_names_and_storage(cpp_build: Any, capsys) -> None:
    records = run_vars(capsys, str(cpp_build.elf), "--json", "--no-cache")
    by_name = {r["name"]: r for r in records}
    assert len(by_name) == len(records)
    assert set(by_name) >= EXPECTED
    optimised = not cpp_build.name.endswith("-O0")
    for name in EXPECTED:
        if optimised and by_name[name]["storage"] in ("none", "discarded"):
            # Folded away by the optimiser, or its section collected (the references' uses are
            # folded): DWARF says so, and gdb agrees (below).
            continue
        assert by_name[name]["storage"] == "static" and by_name[name]["address"], name
    # The register's symbol is stripped: its DWARF address alone makes it a variable.
    assert by_name["periph_reg"]["section"] == ".periph"
    # Arrays of unknown bound: from the defining DIE, and from the symbol's size.
    assert by_name["g_open"]["size"] == 24 and by_name["g_open"]["type"] == "const u32 [6]"
    if cpp_build.name.startswith("g++"):  # clang emits no DIE for the extern declaration
        table = by_name["g_asm_table"]
        assert table["size"] == 12 and table["type"] == "u32 [3]"
    assert by_name["g_ref"]["type"] == "int &"
    program = Program.load(cpp_build.elf, use_cache=False)
    # A unique unqualified or signature-less name still finds its variable.
    assert program.resolve("plain").variable.name == "ns::plain"
    assert program.resolve("local_obj.b").path == "(anonymous namespace)::local_obj.b"
    assert program.resolve("instances").variable.name == "Flags::instances"
    # C++ imports are followed: a namespace alias, a using-declaration, a using-directive.
    assert program.resolve("nsi::var").path == "ns::inner::var"
    assert program.resolve("origin.y").path == "ns::origin.y"
    assert program.resolve("table[2]").address == program.resolve("ns::inner::table[2]").address
    # Inherited members are the derived object's own, and the base is a node of its own.
    multi = program.resolve("g_multi")
    assert program.resolve("g_multi.other_d").address == program.resolve(
        "g_multi.Other").address
    children = [c.path for c in program.children(multi)]
    assert children[:2] == ["g_multi.Base", "g_multi.Other"]
    assert [c.path for c in program.children(program.children(multi)[1])] == [
        "g_multi.other_d", "g_multi.other_c"]
    assert "Flags::instances" not in [m.name for m in program.type_of(
        program.by_name["g_flags"]).members]


def test_every_cpp_leaf_agrees_with_gdb(cpp_build: Any, capsys, tmp_path: Path) -> None:
    leaves = run_vars(capsys, str(cpp_build.elf), "--json", "--flat", "--no-cache")
    names = [r["name"] for r in run_vars(capsys, str(cpp_build.elf), "--json", "--no-cache")]
    leaves = [leaf for leaf in leaves if not leaf["path"].startswith("__")]  # runtime's own
    answers = ask(cpp_build, gdb_query(leaves, names), tmp_path)
    mismatches = []
    optimised = not cpp_build.name.endswith("-O0")
    for leaf, gdb in zip(leaves, answers, strict=True):
        if leaf["address"] is None and gdb.get("address") == 0:
            continue  # dropped by --gc-sections: gdb shows the linker's tombstone address 0
        if "error" in gdb and (leaf["address"] is None or (optimised and ")::" in leaf["path"])):
            # No storage for either of us; or a static of a function that was only inlined,
            # which gdb cannot scope by its signature (the C oracle asks minimal symbols).
            continue
        ours = {k: leaf[k] for k in ("address", "size", "bit_offset", "bit_size", "type")}
        theirs = {k: gdb.get(k) for k in ours}
        if theirs["bit_size"] == 0:  # asked through its container: not a bitfield after all
            theirs.update(bit_offset=None, bit_size=None)
        if ours != theirs:
            mismatches.append((leaf["path"], ours, gdb))
    assert not mismatches, "\n".join(map(str, mismatches))
    assert len(leaves) > 40
    with open_target(f"elf://{cpp_build.elf}") as target:
        session = Session(Program.load(target.elf_path), target)
        wrong = []
        for leaf, gdb in zip(leaves, answers, strict=True):
            if gdb.get("value") is None:
                continue  # pointers and references: their values are relocation-dependent
            value = session.read(leaf["path"])
            if isinstance(gdb["value"], str):
                value = session.format(leaf["path"], value)
            if value != gdb["value"]:
                wrong.append((leaf["path"], value, gdb["value"]))
        assert not wrong, wrong[:10]


def test_both_demanglers_agree() -> None:
    from workbench.introspect import demangle

    names = ["_ZN2ns5inner3varE", "_Z10file2func1i", "_ZN12_GLOBAL__N_16hiddenE",
             "_ZZN5Robot4stepEdE5calls", "plain_c_name"]
    expected = {"_ZN2ns5inner3varE": "ns::inner::var", "_Z10file2func1i": "file2func1(int)",
                "_ZN12_GLOBAL__N_16hiddenE": "(anonymous namespace)::hidden",
                "_ZZN5Robot4stepEdE5calls": "Robot::step(double)::calls"}
    assert demangle.demangle_all(names) == expected  # the C++ runtime's __cxa_demangle
    assert demangle._with_cxxfilt([n for n in names if n.startswith("_Z")]) == expected


@pytest.mark.timeout(240)
@pytest.mark.parametrize("name", ["g++-x86_64-dwarf5-O0", "clang++-x86_64-dwarf4-O0"])
def test_fuzzed_cpp_elves_fail_cleanly(name: str, build_dir: Path, tmp_path: Path) -> None:
    """The C++ paths of the scan (namespaces, class bodies, imports) and the DIE reader on
    damaged input: an ``IntrospectError`` or a load, in bounded time, never a traceback."""
    from test_malformed import fuzz_outcomes

    original = get_cpp_build(name, build_dir).elf.read_bytes()
    outcomes = fuzz_outcomes(original, tmp_path / "mutant.elf", seed=4321, count=60)
    assert outcomes["error"] > 0
