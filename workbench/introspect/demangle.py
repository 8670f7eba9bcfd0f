"""Demangling of C++ (Itanium ABI) symbol names, with the toolchain's own demangler.

The C++ runtime's ``__cxa_demangle`` (libstdc++ or libc++, reached through ``ctypes``) is used
in-process; where no C++ runtime can be loaded, one ``c++filt`` process demangles a whole batch.
The Itanium mangling is the same on every target, so the host's demangler serves ARM and x86
firmware alike. A name that is not mangled, or that neither demangler accepts, comes back as
None and the caller keeps the name DWARF gives.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import shutil
import subprocess
from collections.abc import Iterable
from functools import lru_cache
from typing import Any


@lru_cache(maxsize=1)
def _runtime() -> Any:
    # The usual sonames first: find_library runs ldconfig or the compiler, which takes a while.
    for name, sonames in (("stdc++", ("libstdc++.so.6", "libstdc++.6.dylib")),
                          ("c++", ("libc++.so.1", "libc++.1.dylib"))):
        for candidate in (*sonames, ctypes.util.find_library(name)):
            if candidate is None:
                continue
            try:
                library = ctypes.CDLL(candidate)
                function = library.__cxa_demangle
            except (OSError, AttributeError):
                continue
            function.restype = ctypes.c_void_p
            function.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.c_void_p,
                                 ctypes.POINTER(ctypes.c_int)]
            free = ctypes.CDLL(None).free
            free.argtypes = [ctypes.c_void_p]
            return function, free
    return None


def _with_runtime(names: list[str], runtime: Any) -> dict[str, str]:
    demangle, free = runtime
    result: dict[str, str] = {}
    status = ctypes.c_int()
    for name in names:
        pointer = demangle(name.encode(), None, None, ctypes.byref(status))
        if pointer:
            try:
                if status.value == 0:
                    result[name] = ctypes.string_at(pointer).decode("utf-8", "replace")
            finally:
                free(pointer)
    return result


def _with_cxxfilt(names: list[str]) -> dict[str, str]:
    tool = shutil.which("c++filt") or shutil.which("arm-none-eabi-c++filt")
    if tool is None:
        return {}
    try:
        done = subprocess.run([tool], input="\n".join(names) + "\n", capture_output=True,
                              text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return {}
    lines = done.stdout.splitlines()
    if done.returncode != 0 or len(lines) != len(names):
        return {}
    return {name: line for name, line in zip(names, lines, strict=True) if line != name}


def demangle_all(names: Iterable[str]) -> dict[str, str]:
    """The demangled form of every Itanium-mangled name (``_Z...``) among ``names``."""
    mangled = sorted({n for n in names if n.startswith("_Z")})
    if not mangled:
        return {}
    runtime = _runtime()
    return _with_runtime(mangled, runtime) if runtime is not None else _with_cxxfilt(mangled)
