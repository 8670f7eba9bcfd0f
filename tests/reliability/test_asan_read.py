"""A read past a variable's end on the AddressSanitizer build of the POSIX firmware.

Globals of an ASan build sit between poisoned redzones, all inside the firmware's registered
RAM region; a READ_MEM that runs from a variable into its redzone used to abort the firmware.
The agent now asks the platform which bytes may be touched (``mem_accessible``), so the read
is refused with OUT_OF_RANGE and the firmware keeps serving. The build is made once per
session in ``build/asan`` (cmake, the same sources, ``-fsanitize=address``).
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from firmware_bridge.errors import RemoteError
from firmware_bridge.native import POSIX_EXECUTABLE
from firmware_bridge.protocol import Status
from firmware_bridge.schemes import open_target

REPO = Path(__file__).resolve().parents[2]
ASAN_FLAGS = "-fsanitize=address -fno-omit-frame-pointer"


@pytest.fixture(scope="session")
def asan_native() -> Path:
    build = REPO / "build" / "asan"
    configure = ["cmake", "-S", str(REPO / "firmware"), "-B", str(build),
                 "-DCMAKE_BUILD_TYPE=Debug", f"-DCMAKE_C_FLAGS={ASAN_FLAGS}",
                 f"-DCMAKE_EXE_LINKER_FLAGS={ASAN_FLAGS}",
                 f"-DCMAKE_SHARED_LINKER_FLAGS={ASAN_FLAGS}"]
    for command in (configure, ["cmake", "--build", str(build), "--target", "humanoid_posix",
                                "-j2"]):
        done = subprocess.run(command, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return build / "native"


@pytest.fixture
def native_file(asan_native: Path) -> Callable[[str], Path]:
    """The POSIX firmware from the ASan build (the conftest's posix_firmware uses this)."""

    def find(name: str) -> Path:
        assert name == POSIX_EXECUTABLE, name
        return asan_native / name

    return find


@pytest.fixture
def asan_firmware(posix_firmware) -> Iterator:
    firmware = posix_firmware("tcp")
    yield firmware
    firmware.stop()


def test_a_read_into_a_redzone_is_refused_and_the_firmware_lives(asan_firmware) -> None:
    with open_target(asan_firmware.url, timeout=2.0) as target:
        anchor = target.hello.anchor_address  # fw_identity: a few dozen bytes, then a redzone
        inside = target.read_memory(anchor, 8)
        assert len(inside) == 8
        with pytest.raises(RemoteError) as refused:
            target.read_memory(anchor, 256)
        assert refused.value.status == Status.OUT_OF_RANGE
        # Still alive: it answers, and the same small read still works.
        assert target.status.get().cycle_counter >= 0
        assert target.read_memory(anchor, 8) == inside
    assert asan_firmware.process.poll() is None, (asan_firmware.log_dir / "stderr").read_text()
