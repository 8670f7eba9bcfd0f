"""The firmware's slow-cycle warning names the compute time and the period in one unit (it
once read "… ns of … us"), on the simulated robot with a warning threshold low enough that
the next cycle sets it off."""

from __future__ import annotations

import re
import time

from connection_support import WAIT_S, result_of

from workbench.model.link_worker import LinkSettings, LinkState
from workbench.model.log_buffer import KIND_FIRMWARE


def test_the_slow_cycle_warning_speaks_microseconds_only(connection, sim_url) -> None:
    link, events = connection
    link.connect(LinkSettings(sim_url))
    events.wait_state(LinkState.CONNECTED)
    result_of(link.write_path, "fw_cycle_warn_fraction", "1e-6")  # 10 ns of the 10 ms cycle
    deadline = time.monotonic() + WAIT_S
    found: list[str] = []
    while not found and time.monotonic() < deadline:
        found = [e.text for e in link.log.entries()
                 if e.kind == KIND_FIRMWARE and "slowest cycle" in e.text]
        time.sleep(0.05)
    assert found, "no slow-cycle warning from the firmware"
    assert re.search(r"slowest cycle so far: \d+\.\d{3} us of 10000 us$", found[0]), found[0]
    assert " ns" not in found[0]
