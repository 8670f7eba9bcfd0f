"""Where the bundled firmware build lives: the simulated robot's library, its map, the POSIX binary.

The CMake build installs them into ``firmware_bridge/_native``. An editable install keeps them
in the build tree instead, so the lookup also honours ``FIRMWARE_BRIDGE_NATIVE`` (a directory)
and the package's resource path before giving up with a message that says how to build them.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

SIM_LIBRARY = "libhumanoid_sim.so"
SIM_MAP = "libhumanoid_sim.map"
POSIX_EXECUTABLE = "humanoid_posix"
POSIX_MAP = "humanoid_posix.map"


class NativeBuildMissing(FileNotFoundError):
    """The firmware artefacts are not built or not installed."""


def _candidate_dirs() -> list[Path]:
    dirs: list[Path] = []
    override = os.environ.get("FIRMWARE_BRIDGE_NATIVE")
    if override:
        dirs.append(Path(override))
    dirs.append(Path(__file__).resolve().parent / "_native")
    try:
        traversable = resources.files("firmware_bridge") / "_native"
        dirs.append(Path(str(traversable)))
    except (ModuleNotFoundError, TypeError):
        pass
    return dirs


def native_path(name: str) -> Path:
    """Return the path of one bundled artefact, or raise ``NativeBuildMissing``."""
    for directory in _candidate_dirs():
        candidate = directory / name
        if candidate.is_file():
            return candidate
    raise NativeBuildMissing(
        f"bundled firmware file {name!r} not found; build it with `pip install -e .` "
        "(or set FIRMWARE_BRIDGE_NATIVE to the directory that holds it)"
    )
