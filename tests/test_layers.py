"""The rules of the source tree that the import contracts cannot see.

``scripts/test`` runs ``lint-imports`` for the layers and the forbidden imports (the contracts
are in ``pyproject.toml``). Two rules are checked here instead: every Python module of the
two packages stays within ``MAX_MODULE_LINES``, and importing every module outside
``workbench.gui`` loads no Qt, the lazy imports of the window included, which the contracts
ignore on purpose (they count imports inside functions as well).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("firmware_bridge", "workbench")
MAX_MODULE_LINES = 500
QT_MODULES = ("PySide6", "pyqtgraph", "shiboken6")


def _modules() -> list[Path]:
    return sorted(p for package in PACKAGES for p in (REPO / package).rglob("*.py"))


def test_no_module_is_longer_than_the_limit() -> None:
    modules = _modules()
    assert len(modules) > 50  # the packages were really found
    too_long = {}
    for path in modules:
        with path.open(encoding="utf-8") as f:
            lines = sum(1 for _ in f)
        if lines > MAX_MODULE_LINES:
            too_long[str(path.relative_to(REPO))] = lines
    assert not too_long, f"modules longer than {MAX_MODULE_LINES} lines: {too_long}"


# Imports every module given on the command line, then reports which Qt modules got loaded.
_PROBE = """
import importlib, json, sys
for name in sys.argv[1:]:
    importlib.import_module(name)
qt = sorted(m for m in sys.modules if m.split(".")[0] in {qt!r})
print(json.dumps({{"imported": len(sys.argv) - 1, "qt": qt}}))
"""


def test_importing_everything_outside_the_gui_loads_no_qt() -> None:
    names = []
    for path in _modules():
        parts = path.relative_to(REPO).with_suffix("").parts
        if parts[:2] == ("workbench", "gui") or parts[-1] == "__main__":
            continue
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    assert "workbench.cli.cmd_gui" in names and "firmware_bridge.target" in names
    # A fresh interpreter: this one has Qt loaded already (pytest-qt).
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(qt=set(QT_MODULES)), *names],
        capture_output=True, text=True, timeout=120, cwd=REPO, env=env, check=False)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["imported"] == len(names)
    assert report["qt"] == [], "Qt loaded outside workbench.gui"
