"""Builds of the C++ fixture zoo (zoo.cpp + zoo2.cpp + zoo_table.s) for every toolchain, at test
time: g++ and clang++ on x86-64 with DWARF 2, 4 and 5, arm-none-eabi-g++ for a Cortex-M3, and
sh4-linux-gnu-g++ for big-endian SuperH. Every build strips the symbol of the memory-mapped
register ``periph_reg``, which must stay a real variable through its DWARF address alone.
"""

from __future__ import annotations

from pathlib import Path

from fixture_builds import FIXTURES, GC, Build, _run

SOURCES = [FIXTURES / "zoo.cpp", FIXTURES / "zoo2.cpp", FIXTURES / "zoo_table.s"]
CXX = ["-std=c++17", "-fno-exceptions", "-fno-rtti", *GC]

CPP_BUILD_NAMES = [
    "g++-x86_64-dwarf2-O0", "g++-x86_64-dwarf4-O0", "g++-x86_64-dwarf5-O0", "g++-x86_64-dwarf5-O2",
    "clang++-x86_64-dwarf2-O0", "clang++-x86_64-dwarf4-O0", "clang++-x86_64-dwarf5-O2",
    "g++-cortex-m3-dwarf4-O2", "g++-cortex-m3-dwarf5-O2", "g++-sh-be-dwarf4-O1",
]  # fmt: skip

_BUILT: dict[str, Build] = {}


def _strip_register(elf: Path, objcopy: str, out: Path) -> None:
    _run([objcopy, "--strip-symbol=periph_reg", str(elf)], out)


def get_cpp_build(name: str, out: Path) -> Build:
    if name in _BUILT:
        return _BUILT[name]
    compiler, _, rest = name.partition("-")
    target, _, flags = rest.partition("-dwarf")
    dwarf, opt = flags.split("-")
    elf = out / name
    common = [f"-gdwarf-{dwarf}", f"-{opt}", *CXX]
    if target == "x86_64":
        _run([compiler, *common, "-Wl,--gc-sections", f"-Wl,-Map={elf}.map",
              *map(str, SOURCES), "-o", str(elf)], out)
        _strip_register(elf, "objcopy", out)
        build = Build(name, elf, Path(f"{elf}.map"), "gdb", "little")
    elif target == "cortex-m3":
        _run(["arm-none-eabi-g++", "-mcpu=cortex-m3", "-mthumb", *common, "-ffreestanding",
              "-nostdlib", "-Wl,--gc-sections", "-T", str(FIXTURES / "cortex_m.ld"),
              f"-Wl,-Map={elf}.map", *map(str, SOURCES), "-o", str(elf), "-lgcc"], out)
        _strip_register(elf, "arm-none-eabi-objcopy", out)
        build = Build(name, elf, Path(f"{elf}.map"), "gdb-multiarch", "little")
    else:
        objects = []
        for source in SOURCES:
            obj = out / f"{name}-{source.stem}.o"
            _run(["sh4-linux-gnu-g++", "-mb", *common, "-ffreestanding", "-c", str(source),
                  "-o", str(obj)], out)
            objects.append(str(obj))
        _run(["sh-elf-ld", "-EB", "--gc-sections", "-e", "main", "-T",
              str(FIXTURES / "superh.ld"), f"-Map={elf}.map", *objects, "-o", str(elf)], out)
        _strip_register(elf, "sh4-linux-gnu-objcopy", out)
        build = Build(name, elf, Path(f"{elf}.map"), "gdb-multiarch", "big")
    _BUILT[name] = build
    return build
