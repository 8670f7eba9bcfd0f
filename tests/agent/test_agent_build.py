"""The agent builds alone for a Cortex-M3, C99 with warnings as errors, and needs no floating
point of its own: compiled with soft float, its only soft-float calls are the single-float
compares of the F32 parameters' range checks in param.c, and no double helper at all."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

AGENT = Path(__file__).resolve().parents[2] / "firmware" / "agent"
FLOAT_HELPER = re.compile(r"__aeabi_(f\w+|d\w+|[iu]i?2[fd]|u?l2[fd])$")
FLAGS = ["-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft", "-Os", "-std=c99", "-Wall", "-Wextra",
         "-Wpedantic", "-Werror", "-ffunction-sections", f"-I{AGENT}"]


def _undefined(obj: Path) -> set[str]:
    out = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def test_the_agent_alone_compiles_for_cortex_m3_without_floating_point(tmp_path) -> None:
    for tool in ("arm-none-eabi-gcc", "arm-none-eabi-nm"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is missing: install the Debian package gcc-arm-none-eabi")
    sources = sorted(AGENT.glob("*.c"))
    assert len(sources) == 13
    helpers: dict[str, set[str]] = {}
    for source in sources:
        obj = tmp_path / (source.stem + ".o")
        result = subprocess.run(["arm-none-eabi-gcc", *FLAGS, "-c", str(source), "-o", str(obj)],
                                capture_output=True, text=True, check=False)
        assert result.returncode == 0, result.stderr
        used = {s for s in _undefined(obj) if FLOAT_HELPER.match(s)}
        if used:
            helpers[source.name] = used
    assert set(helpers) == {"param.c"}, helpers
    assert helpers["param.c"] <= {"__aeabi_fcmpeq", "__aeabi_fcmplt", "__aeabi_fcmpgt",
                                  "__aeabi_fcmple", "__aeabi_fcmpge", "__aeabi_fcmpun"}
    # Nothing outside itself but the C library's string functions and vsnprintf (the log).
    libc = {"memcpy", "memset", "memcmp", "memmove", "strlen", "strcmp", "vsnprintf"}
    defined_here = set()
    undefined = set()
    for obj in tmp_path.glob("*.o"):
        undefined |= _undefined(obj)
        out = subprocess.run(["arm-none-eabi-nm", "--defined-only", str(obj)],
                             capture_output=True, text=True, check=True).stdout
        defined_here |= {line.split()[-1] for line in out.splitlines() if line.strip()}
    outside = {s for s in undefined - defined_here
               if not s.startswith("__aeabi_") and not s.startswith("__start_")
               and not s.startswith("__stop_")}
    assert outside <= libc, outside
