"""The scenarios of issue 20 on the Cortex-M build, in full (``slow``: WORKBENCH_SLOW=1)."""

from __future__ import annotations

import pytest

from firmware_bridge.qemu import CortexMImage
from workbench import sim


@pytest.mark.slow
@pytest.mark.timeout(3600)
@pytest.mark.parametrize("name", ["stand", "walk-forward", "turn", "push-walking",
                                  "fall-matrix"])
def test_scenario_passes_on_the_cortex_m_build(name: str, hil_image: CortexMImage) -> None:
    result = sim.run(sim.load(name), platform="cortex-m", elf=hil_image.elf)
    assert result.passed, result.checks
