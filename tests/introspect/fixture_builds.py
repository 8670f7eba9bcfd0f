"""Builds of the introspection fixture (kitchen.c + other.c) for every toolchain, at test time.

Each build goes into the given directory with its GNU ld map file, once per session. The
toolchains are installed by ``scripts/bootstrap.sh --with-tests`` (which ``scripts/test`` runs);
a missing one is a failure, not a skip, so that an incomplete machine cannot pass silently.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"
SOURCES = [FIXTURES / "kitchen.c", FIXTURES / "other.c"]
GC = ["-ffunction-sections", "-fdata-sections"]


@dataclass(frozen=True)
class Build:
    name: str
    elf: Path
    map: Path
    gdb: str
    byte_order: str


def _run(cmd: list[str], cwd: Path) -> None:
    if shutil.which(cmd[0]) is None:
        pytest.fail(f"{cmd[0]} is not installed; run scripts/bootstrap.sh --with-tests")
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120,
                          env={"LANG": "C", "PATH": "/usr/bin:/bin:/usr/local/bin"})
    if done.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed:\n{done.stderr}")


def _x86(out: Path, dwarf: int, opt: str) -> Build:
    name = f"x86_64-dwarf{dwarf}-{opt}"
    elf = out / name
    _run(["gcc", f"-gdwarf-{dwarf}", f"-{opt}", *GC, "-Wl,--gc-sections",
          "-Wl,--defsym=linker_var=g_i32",
          "-Wl,--defsym=linker_opaque=g_opaque", f"-Wl,-Map={elf}.map", *map(str, SOURCES),
          "-o", str(elf)], out)
    return Build(name, elf, Path(f"{elf}.map"), "gdb", "little")


def _arm(out: Path, dwarf: int) -> Build:
    name = f"cortex-m3-dwarf{dwarf}"
    elf = out / name
    _run(["arm-none-eabi-gcc", "-mcpu=cortex-m3", "-mthumb", f"-gdwarf-{dwarf}", "-O2",
          "-ffreestanding", "-nostdlib", *GC, "-Wl,--gc-sections", "-Wl,--defsym=linker_var=g_i32",
          "-Wl,--defsym=linker_opaque=g_opaque",
          "-T", str(FIXTURES / "cortex_m.ld"), f"-Wl,-Map={elf}.map", *map(str, SOURCES),
          "-o", str(elf), "-lgcc"], out)
    return Build(name, elf, Path(f"{elf}.map"), "gdb-multiarch", "little")


def _superh(out: Path, dwarf: int) -> Build:
    name = f"sh-be-dwarf{dwarf}"
    elf = out / name
    objects = []
    for source in SOURCES:
        obj = out / f"{name}-{source.stem}.o"
        _run(["sh4-linux-gnu-gcc", "-mb", "-O1", f"-gdwarf-{dwarf}", "-ffreestanding", *GC,
              "-c", str(source), "-o", str(obj)], out)
        objects.append(str(obj))
    _run(["sh-elf-ld", "-EB", "--gc-sections", "--defsym=linker_var=g_i32",
          "--defsym=linker_opaque=g_opaque", "-T", str(FIXTURES / "superh.ld"),
          f"-Map={elf}.map", *objects, "-o", str(elf)], out)
    return Build(name, elf, Path(f"{elf}.map"), "gdb-multiarch", "big")


BUILD_NAMES = [f"x86_64-dwarf{d}-{o}" for d in (3, 4, 5) for o in ("O0", "O2")] + [
    "cortex-m3-dwarf4", "cortex-m3-dwarf5", "sh-be-dwarf3", "sh-be-dwarf5",
]


_BUILT: dict[str, Build] = {}


def get_build(name: str, out: Path) -> Build:
    if name not in _BUILT:
        rest = name.partition("-dwarf")[2]
        if name.startswith("x86_64"):
            dwarf, opt = rest.split("-")
            _BUILT[name] = _x86(out, int(dwarf), opt)
        elif name.startswith("cortex"):
            _BUILT[name] = _arm(out, int(rest))
        else:
            _BUILT[name] = _superh(out, int(rest))
    return _BUILT[name]


