"""Benchmark: listing every variable of a large real-world ELF, against gdb, in one run.

Measures, each in a fresh child process (wall time and peak RSS from ``wait4``):
gdb's ``info variables -n``; the whole ``workbench vars ELF --json`` process as a user runs it,
cold (empty cache) and warm (second run); ``Program.load`` alone, cold and warm; and, inside a
warm child, the time to expand single variables' types on demand; and the window (offscreen,
warm cache): the time from opening the ELF as ``elf://`` to the first tree rows, in the model
and painted. Prints the ratios to gdb side by side, and the load average. The default ELF is a
libpython with DWARF 5 debug info; pass another path as the first argument. A missing file is
reported as skipped, not as a failure.

    .venv/bin/python bench/introspect.py [ELF]
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CANDIDATES = [
    "/root/.pyenv/versions/3.11.*/lib/libpython3.11.so.1.0",
    "/usr/lib/debug/.build-id/*/*.debug",
]

CHILD = r"""
import json, random, sys, time
t0 = time.perf_counter()
from workbench.introspect.program import Program
program = Program.load(sys.argv[1])
listing = [(v.name, v.address, v.section) for v in program.variables]
t1 = time.perf_counter()
result = {"load_s": t1 - t0, "variables": len(listing), "from_cache": program.from_cache}
if sys.argv[2] == "expand":
    rng = random.Random(7)
    sample = rng.sample([v for v in program.variables if v.type_offset is not None], 200)
    first = time.perf_counter()
    program.type_of(sample[0]).spell()
    result["first_expand_s"] = time.perf_counter() - first
    worst = 0.0
    worst_name = ""
    for var in sample:
        start = time.perf_counter()
        node = program.node(var)
        for _ in program.leaves(node, 256):
            pass
        took = time.perf_counter() - start
        if took > worst:
            worst, worst_name = took, var.name
    result["worst_expand_s"] = worst
    result["worst_expand_name"] = worst_name
print(json.dumps(result))
"""

# The window, offscreen: construct it, show it, open the ELF as ``elf://`` (the link worker
# loads the Program, the tree model gets it) and time the first rows in the tree's model and
# the first paint of its viewport with them (the view lays out the page and asks each row
# whether it has children, which builds the struct types of the first page).
WINDOW = r"""
import json, sys, time
t0 = time.perf_counter()
from PySide6.QtWidgets import QApplication
from workbench.gui.main_window import MainWindow
from workbench.model.link_worker import LinkSettings
elf = sys.argv[1]
app = QApplication([])
t_imported = time.perf_counter()
window = MainWindow()
window.show()
app.processEvents()
window.repaint()  # the first paint of the empty window is not part of opening the ELF
t_open = time.perf_counter()
window.connect_to(LinkSettings(f"elf://{elf}", elf))
model = window.tree.model
while model.rowCount() == 0 and time.perf_counter() < t_open + 300:
    app.processEvents()
    time.sleep(0.001)
t_rows = time.perf_counter()
window.tree.view.viewport().repaint()
t_painted = time.perf_counter()
rows = model.rowCount()
window.connection.stop()
print(json.dumps({"start_s": t_imported - t0, "window_s": t_open - t_imported,
                  "rows_s": t_rows - t_open, "painted_s": t_painted - t_open,
                  "total_s": t_painted - t0, "rows": rows}))
"""


CPU: dict[int, float] = {}  # CPU seconds (user + system) of each measured run, by its wall time id


def measure(cmd: list[str], env: dict[str, str]) -> tuple[float, int, str]:
    """Wall seconds, peak RSS in MB and stdout of one child process (its CPU time goes in
    ``CPU``, keyed by ``id`` of the returned wall time)."""
    start = time.perf_counter()
    with subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL) as proc:
        out = proc.stdout.read().decode() if proc.stdout else ""
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[0]} exited with {proc.returncode}")
    CPU[id(wall)] = usage.ru_utime + usage.ru_stime
    return wall, usage.ru_maxrss // 1024, out


def find_elf() -> Path | None:
    for pattern in CANDIDATES:
        for match in sorted(glob.glob(pattern)):
            return Path(match)
    return None


def main() -> int:
    elf = Path(sys.argv[1]) if len(sys.argv) > 1 else find_elf()
    if elf is None or not elf.is_file():
        where = elf or f"searched {CANDIDATES}"
        print(f"skipped: no large ELF with debug info found ({where})")
        return 0
    gdb = shutil.which("gdb")
    if gdb is None:
        print("skipped: gdb is not installed (needed as the reference)")
        return 0
    venv = ROOT / ".venv" / "bin" / "python"
    python = str(venv) if venv.exists() else sys.executable
    print(f"ELF: {elf} ({elf.stat().st_size / 1e6:.1f} MB); load average at the start: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as pycache:
        # Compiled bytecode as an installed package has it (pip writes it at install time),
        # kept out of the source tree; compiled once before anything is measured.
        env = dict(os.environ, XDG_CACHE_HOME=cache, PYTHONPATH=str(ROOT),
                   PYTHONPYCACHEPREFIX=pycache)
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        measure([python, "-c", "import workbench.cli.cmd_vars, workbench.introspect.dwarf_dies"],
                env)
        gdb_cmd = [gdb, "-batch", "-nx", "-ex", "info variables -n", str(elf)]
        gdb_s, gdb_mb, _ = measure(gdb_cmd, env)
        cli = [python, "-m", "workbench.cli", "vars", str(elf), "--json"]
        cli_cold_s, cli_cold_mb, cli_cold_out = measure(cli, env)
        cli_warm_s, cli_warm_mb, cli_warm_out = measure(cli, env)
        assert cli_cold_out == cli_warm_out, "the warm listing differs from the cold one"
        shutil.rmtree(cache)
        cold_s, cold_mb, cold_out = measure([python, "-c", CHILD, str(elf), "list"], env)
        warm_s, warm_mb, warm_out = measure([python, "-c", CHILD, str(elf), "list"], env)
        _, _, expand_out = measure([python, "-c", CHILD, str(elf), "expand"], env)
        bare_s, _, _ = measure([python, "-c", "pass"], env)
        window = open_in_window(python, elf, env)
    cold, warm, expand = json.loads(cold_out), json.loads(warm_out), json.loads(expand_out)
    assert not cold["from_cache"] and warm["from_cache"]
    rows = [
        ("gdb info variables -n", gdb_s, gdb_mb, "1.00"),
        (f"workbench vars --json, cold ({len(json.loads(cli_cold_out))} vars)", cli_cold_s,
         cli_cold_mb, f"{cli_cold_s / gdb_s:.2f} (target <= 1.0)"),
        ("workbench vars --json, warm", cli_warm_s, cli_warm_mb,
         f"{cli_warm_s / gdb_s:.2f} (target <= 0.1)"),
        (f"Program.load cold ({cold['variables']} variables)", cold_s, cold_mb,
         f"{cold_s / gdb_s:.2f}"),
        ("Program.load warm, from cache", warm_s, warm_mb, f"{warm_s / gdb_s:.2f}"),
    ]
    gdb_cpu = CPU[id(gdb_s)]
    print(f"{'run':<44}{'wall s':>8}{'cpu s':>7}{'peak MB':>9}  wall ratio to gdb        cpu ratio")
    for name, seconds, mb, ratio in rows:
        cpu = CPU[id(seconds)]
        print(f"{name:<44}{seconds:>8.2f}{cpu:>7.2f}{mb:>9}  {ratio:<24}{cpu / gdb_cpu:.2f}")
    print("(on a busy machine the wall times swing from run to run; the CPU times do not)")
    print(f"peak memory ratio (vars --json cold / gdb): {cli_cold_mb / gdb_mb:.2f} "
          "(target <= 2.0)")
    print(f"in-process load times: cold {cold['load_s']:.2f} s, warm {warm['load_s']:.3f} s "
          f"(warm in-process / gdb: {warm['load_s'] / gdb_s:.2f}); a bare interpreter start "
          f"takes {bare_s:.2f} s of each wall time")
    print(f"type expansion: first (opens DWARF) {expand['first_expand_s'] * 1000:.1f} ms; "
          f"worst of 200 variables {expand['worst_expand_s'] * 1000:.1f} ms "
          f"({expand['worst_expand_name']}; target < 50 ms)")
    if window is None:
        print("window: skipped (PySide6 cannot start here)")
    else:
        print(f"window, warm, opening the ELF as elf://: first {window['rows']} tree rows in the "
              f"model after {window['rows_s']:.2f} s, painted after {window['painted_s']:.2f} s "
              f"(target <= 1 s); the process started, imported Qt and the window "
              f"({window['start_s']:.2f} s) and built it ({window['window_s']:.2f} s) first, "
              f"{window['total_s']:.2f} s in all")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


def open_in_window(python: str, elf: Path, env: dict[str, str]) -> dict | None:
    """The window's figures (``WINDOW``), warm: the best of two runs, as the tree's speed is
    what is measured, not the other agents' load; ``None`` where Qt cannot start."""
    with tempfile.TemporaryDirectory() as config:
        window_env = dict(env, XDG_CONFIG_HOME=config)  # the user's window settings untouched
        window_env.setdefault("QT_QPA_PLATFORM", "offscreen")
        runs = []
        for _ in range(2):
            try:
                _, _, out = measure([python, "-c", WINDOW, str(elf)], window_env)
            except RuntimeError:
                return None
            runs.append(json.loads(out))
    return min(runs, key=lambda run: run["painted_s"])


if __name__ == "__main__":
    sys.exit(main())
