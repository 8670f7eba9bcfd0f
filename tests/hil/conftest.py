"""Fixtures of the hardware-in-the-loop tests: the Cortex-M image, built once per session.

The tests need qemu-system-arm and the arm-none-eabi toolchain; when one is missing they fail
with a message naming the package, they do not skip. The full scenarios on the Cortex-M build
take minutes each (the board stops some 30 times per 10 ms cycle; 0.05-0.3x real time on this
machine), so they carry the ``slow`` mark and run only with ``WORKBENCH_SLOW=1``.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from firmware_bridge.qemu import CortexMImage, build_image


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: a full scenario on the Cortex-M build (minutes)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if os.environ.get("WORKBENCH_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="a full Cortex-M scenario: set WORKBENCH_SLOW=1 to run it")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def _require(tool: str, package: str) -> None:
    if shutil.which(tool) is None:
        pytest.fail(f"{tool} is missing: install the Debian package {package}")


@pytest.fixture(scope="session")
def hil_image() -> CortexMImage:
    _require("qemu-system-arm", "qemu-system-arm")
    prebuilt = os.environ.get("CORTEX_M_ELF")
    if prebuilt:
        elf = Path(prebuilt)
        return CortexMImage(elf, elf.with_suffix(".map"))
    _require("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    return build_image()
