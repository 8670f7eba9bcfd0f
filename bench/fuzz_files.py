"""Mutated ELF and map files through the ``Program`` loader: the file half of ``fuzz_link.py``.

Each mutant of the firmware's ELF (bytes flipped anywhere, in the headers, in the DWARF, in
the build-id note or only in ``.text``; truncated; a range zeroed; a section header made to
point past the end) or of its map file (truncated, lines dropped or repeated, digits changed,
noise) is loaded in-process as ``workbench vars`` loads it, every variable's type resolved and
its leaves walked. ``clean``: it loads, or fails with ``IntrospectError``; ``crash``: any other
exception; ``hang``: still running after ``limit`` seconds. ``wrong`` has an oracle where there
is one: a mutant that changed only code bytes, or only the map, must list exactly the
original's variables at the original's addresses. A few mutants, and files that are not
regular files (a FIFO, ``/dev/zero``, a directory), also go through ``workbench vars`` as a
subprocess, which must end in one ``workbench: error:`` line or a listing, never a traceback.
"""

from __future__ import annotations

import os
import random
import resource
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Any

from fuzz_frames import Tally

from workbench.introspect.program import IntrospectError, Program

LIMIT_S = 10.0
CLI_LIMIT_S = 20.0
CLI_MEMORY = 2 << 30  # address space of a `vars` subprocess: /dev/zero as a map must not eat RAM
REPO = Path(__file__).resolve().parents[1]


class _Hang(Exception):
    pass


def _sections(elf: Path) -> dict[str, tuple[int, int]]:
    """Section name -> (file offset, size), for mutations aimed at one part of the file."""
    from elftools.elf.elffile import ELFFile

    with open(elf, "rb") as stream:
        return {s.name: (s["sh_offset"], s["sh_size"]) for s in ELFFile(stream).iter_sections()
                if s["sh_type"] != "SHT_NOBITS" and s["sh_size"]}


def mutate_elf(rng: random.Random, data: bytes, sections: dict[str, tuple[int, int]],
               shoff: int) -> tuple[bytes, str]:
    """One mutant and what was done (``code`` when only ``.text`` bytes changed)."""
    out = bytearray(data)

    def flip(lo: int, hi: int, n: int) -> None:
        for _ in range(n):
            out[rng.randrange(lo, hi)] = rng.randrange(256)

    kind = rng.choice(("any", "header", "shdr", "dwarf", "dwarf", "note", "code", "truncate",
                       "zero", "huge"))
    if kind == "any":
        flip(0, len(out), rng.randint(1, 50))
    elif kind == "header":
        flip(0, 64, rng.randint(1, 4))
    elif kind == "shdr":
        flip(shoff, len(out), rng.randint(1, 8))
    elif kind in ("dwarf", "note", "code"):
        names = {"dwarf": [n for n in sections if n.startswith(".debug_")],
                 "note": [n for n in sections if n.startswith(".note")],
                 "code": [".text"]}[kind]
        offset, size = sections[rng.choice(names)]
        flip(offset, offset + size, rng.randint(1, 30))
    elif kind == "truncate":
        del out[rng.randrange(len(out)) :]
    elif kind == "zero":
        start = rng.randrange(len(out))
        out[start : start + rng.randint(1, 4096)] = bytes(min(len(out) - start, 4096))
        out = out[: len(data)]
    else:  # a section header's offset or size made huge
        entry = shoff + 64 * rng.randrange(max(1, (len(out) - shoff) // 64))
        field = entry + rng.choice((24, 32))
        out[field : field + 8] = rng.randrange(1 << 63).to_bytes(8, "little")
        out = out[: len(data)]
    return bytes(out), kind


def mutate_map(rng: random.Random, text: bytes) -> tuple[bytes, str]:
    lines = text.split(b"\n")
    kind = rng.choice(("truncate", "drop", "repeat", "digits", "noise", "long"))
    if kind == "truncate":
        return text[: rng.randrange(len(text))], kind
    if kind == "drop":
        for _ in range(rng.randint(1, 50)):
            del lines[rng.randrange(len(lines))]
    elif kind == "repeat":
        i = rng.randrange(len(lines))
        lines[i:i] = lines[i : i + rng.randint(1, 20)] * rng.randint(2, 5)
    elif kind == "digits":
        out = bytearray(text)
        for _ in range(rng.randint(1, 40)):
            i = rng.randrange(len(out))
            if chr(out[i]) in "0123456789abcdef":
                out[i] = ord(rng.choice("0123456789abcdefx "))
        return bytes(out), kind
    elif kind == "noise":
        i = rng.randrange(len(lines))
        lines[i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 200)))
    else:
        lines.insert(rng.randrange(len(lines)), b"0x" + b"f" * rng.randint(100, 100_000))
    return b"\n".join(lines), kind


def _signature(program: Program) -> list[tuple[str, int | None]]:
    return sorted((v.name, v.address) for v in program.variables)


def _exercise(elf: Path, map_path: Path | None) -> Program:
    program = Program.load(elf, map_path=map_path, use_cache=False)
    for var in program.variables:
        try:
            node = program.node(var)
            for _ in zip(range(8), program.leaves(node, 2), strict=False):
                pass
        except IntrospectError:
            continue
    return program


def _load_limited(elf: Path, map_path: Path | None, limit: float) -> tuple[str, Any]:
    """("ok", program) / ("error", message) / ("crash", traceback) / ("hang", "")."""

    def on_alarm(*_: object) -> None:
        raise _Hang()

    # pytest-timeout may own the interval timer: keep what it had left and give it back.
    old_handler = signal.signal(signal.SIGALRM, on_alarm)
    old_delay, old_interval = signal.setitimer(signal.ITIMER_REAL, limit)
    began = time.monotonic()
    try:
        return "ok", _exercise(elf, map_path)
    except _Hang:
        return "hang", ""
    except IntrospectError as exc:
        return "error", str(exc)
    except Exception:  # the finding itself: anything else is a crash of the loader
        return "crash", traceback.format_exc(limit=-4)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old_handler)
        if old_delay:
            left = max(0.001, old_delay - (time.monotonic() - began))
            signal.setitimer(signal.ITIMER_REAL, left, old_interval)


def fuzz_files(elf: Path, map_path: Path, count: int, workdir: Path, *, seed: int = 1,
               cli_count: int = 5, special: bool = True, limit: float = LIMIT_S) -> list[Tally]:
    """``count`` mutants in-process (ELF and map alternately), ``cli_count`` through the CLI."""
    rng = random.Random(seed)
    data, text = elf.read_bytes(), map_path.read_bytes()
    sections = _sections(elf)
    shoff = int.from_bytes(data[0x28:0x30], "little")
    reference = _signature(_exercise(elf, map_path))
    loader, cli = Tally("mutated ELF/map in-process"), Tally("mutated files via `vars`")
    began = time.monotonic()
    keep: list[tuple[Path, Path | None]] = []
    for i in range(count):
        mutant_elf, mutant_map = workdir / f"m{i}.elf", workdir / f"m{i}.map"
        if i % 2 == 0:
            body, kind = mutate_elf(rng, data, sections, shoff)
            mutant_elf.write_bytes(body)
            mutant_map, oracle = map_path, kind == "code"
        else:
            body, kind = mutate_map(rng, text)
            mutant_elf = elf
            mutant_map.write_bytes(body)
            oracle = True
        outcome, detail = _load_limited(mutant_elf, mutant_map, limit)
        loader.tried += 1
        where = f"{kind} mutant {mutant_elf.name if i % 2 == 0 else mutant_map.name}"
        if outcome in ("ok", "error"):
            if oracle and (outcome == "error" or _signature(detail) != reference):
                outcome = "wrong"
                detail = (f"variables differ from the original's "
                          f"({detail if isinstance(detail, str) else 'listing'})")
            else:
                outcome = "clean"
        loader.add(outcome, f"{where}: {str(detail).strip()}")
        if outcome != "clean" or (len(keep) < cli_count
                                  and rng.random() < 4 * cli_count / max(1, count)):
            keep.append((mutant_elf, mutant_map))  # findings, and a sample for the CLI
        else:
            for path in (mutant_elf, mutant_map):
                if path not in (elf, map_path):
                    path.unlink(missing_ok=True)
    loader.seconds = time.monotonic() - began
    began = time.monotonic()
    cases = list(keep[:cli_count]) + (_special_files(workdir, elf) if special else [])
    for mutant_elf, mutant_map in cases:
        cli.tried += 1
        outcome, detail = _run_vars(mutant_elf, mutant_map, workdir)
        cli.add(outcome, f"vars {mutant_elf} --map {mutant_map}: {detail}")
    cli.seconds = time.monotonic() - began
    return [loader, cli]


def _special_files(workdir: Path, elf: Path) -> list[tuple[Path, Path | None]]:
    fifo = workdir / "fifo"
    if not fifo.exists():
        os.mkfifo(fifo)
    return [(fifo, None), (elf, fifo), (elf, Path("/dev/zero")), (workdir, None)]


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CLI_MEMORY, CLI_MEMORY))


def _run_vars(elf: Path, map_path: Path | None, workdir: Path) -> tuple[str, str]:
    argv = [sys.executable, "-m", "workbench.cli", "vars", str(elf), "--no-cache"]
    if map_path is not None:
        argv += ["--map", str(map_path)]
    env = {**os.environ, "PYTHONPATH": str(REPO), "XDG_CACHE_HOME": str(workdir / "cache")}
    try:
        done = subprocess.run(argv, capture_output=True, timeout=CLI_LIMIT_S, env=env,
                              stdin=subprocess.DEVNULL, preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        return "hang", f"no end within {CLI_LIMIT_S:g} s"
    err = done.stderr.decode(errors="replace")
    if "Traceback" in err or done.returncode not in (0, 1):
        return "crash", f"exit {done.returncode}: {err.strip()[-1500:]}"
    errors = [line for line in err.splitlines() if line.startswith("workbench: error:")]
    if done.returncode == 1 and len(errors) != 1:
        return "wrong", f"exit 1 without one clear error line: {err.strip()[-500:]}"
    return "clean", ""
