"""Test-side half of the gdb oracle: asks ``gdb -batch`` about a list of C expressions.

``ask`` writes the expressions for ``gdb_oracle.py`` (which runs inside gdb's own Python) and
returns gdb's answers in the same order: address, size and type, and for a bitfield (given as
its containing object and member name) the bit position and width gdb reports.
"""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ORACLE = Path(__file__).parent / "gdb_oracle.py"


def gdb_expression(path: str) -> str:
    """Our ``scope::name`` paths in gdb's spelling, ``'scope'::name``."""
    head, sep, rest = path.rpartition("::")
    if not sep:
        return path
    scope = head.split("::")[-1]
    return f"'{scope}'::{rest}"


def ask(build: Any, query: list[dict], tmp_path: Path, *, before: Sequence[str] = (),
        after: Sequence[str] = ()) -> list[dict]:
    """gdb's answer for each ``{"expr": ...}`` (plus ``parent``/``member`` for a bitfield).

    ``before`` and ``after`` are gdb commands run around the oracle (``target remote``, then
    ``continue``, ... ``disconnect`` to ask a live process instead of the file).
    """
    (tmp_path / "in.json").write_text(json.dumps(query))
    env = dict(os.environ, ORACLE_IN=str(tmp_path / "in.json"),
               ORACLE_OUT=str(tmp_path / "out.json"))
    commands = [part for command in before for part in ("-ex", command)]
    commands += ["-x", str(ORACLE)] + [part for command in after for part in ("-ex", command)]
    done = subprocess.run([build.gdb, "-batch", "-nx", *commands, str(build.elf)],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    answers = json.loads((tmp_path / "out.json").read_text())
    assert len(answers) == len(query)
    return answers
