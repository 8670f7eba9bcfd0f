"""The cross-built image itself: an ARM ELF with DWARF, a map file, and a variable tree that
agrees with gdb-multiarch's reading of the same file.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from elftools.elf.elffile import ELFFile

EM_ARM = 40
HERE = Path(__file__).resolve().parent


def test_image_is_a_32_bit_little_endian_arm_elf_with_debug_info(image, program) -> None:
    with open(image.elf, "rb") as stream:
        elf = ELFFile(stream)
        assert elf["e_machine"] == "EM_ARM" and elf.elfclass == 32 and elf.little_endian
        assert elf.has_dwarf_info()
        names = {s.name for s in elf.iter_sections()}
    assert {".isr_vector", ".note.gnu.build-id", ".text", ".data", ".bss", ".debug_info"} <= names
    assert len(program.build_id) == 20
    assert program.address_size == 4 and program.byte_order == "little"


def test_map_file_lists_the_linker_scripts_memory(image) -> None:
    text = image.map.read_text()
    assert "Memory Configuration" in text
    assert "FLASH            0x00000000         0x00400000" in text
    assert "RAM              0x20000000         0x00400000" in text
    assert "cm_startup.c" in text


def _gdb_expressions(program) -> list[str]:
    names = [v.name for v in program.variables
             if v.storage == "static" and v.function is None and "::" not in v.name
             and v.address is not None]
    expressions = list(names)
    for root in ("cm_uarts", "sched_stats", "proto_link", "cm_adc_stub"):
        expressions += [leaf.path for leaf in program.leaves(program.resolve(root))
                        if not leaf.is_bitfield]
    return expressions


def test_variable_tree_agrees_with_gdb_multiarch(image, program, tmp_path) -> None:
    gdb = shutil.which("gdb-multiarch")
    if gdb is None:
        pytest.fail("gdb-multiarch is missing: install the Debian package gdb-multiarch")
    expressions = _gdb_expressions(program)
    assert {"fw_identity", "cm_uarts", "cm_load_alarm_threshold", "sched_stats"} <= set(
        expressions)
    assert "cm_uarts[1].rx.head" in expressions
    query, answer = tmp_path / "in.json", tmp_path / "out.json"
    query.write_text(json.dumps(expressions))
    env = dict(os.environ, PROBE_IN=str(query), PROBE_OUT=str(answer))
    subprocess.run([gdb, "-batch", "-nx", "-x", str(HERE / "gdb_probe.py"), str(image.elf)],
                   env=env, check=True, capture_output=True, timeout=120)
    seen = json.loads(answer.read_text())
    mismatches = []
    for expr in expressions:
        node = program.resolve(expr)
        gdb_view = seen[expr]
        # Linker symbols declared as `extern uint8_t x[]` have no size: gdb says 0.
        size = node.size if node.size is not None else 0
        if "error" in gdb_view or (gdb_view["address"], gdb_view["size"]) != (
                node.address, size):
            mismatches.append((expr, gdb_view, node.address, node.size))
    assert not mismatches
    assert len(expressions) > 60
