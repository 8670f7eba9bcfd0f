"""The lockstep board's PC UART on a TCP port: what ``workbench qemu --body`` opens."""

from __future__ import annotations

import time

from firmware_bridge.hil import HilRobot
from firmware_bridge.hil.serve import PcServer
from firmware_bridge.qemu import CortexMImage
from firmware_bridge.schemes import open_target


def test_a_target_attaches_over_the_served_uart(hil_image: CortexMImage) -> None:
    robot = HilRobot(hil_image.elf)
    server = PcServer(robot).start()
    try:
        assert server.url.startswith("socket://127.0.0.1:")
        with open_target(server.url) as target:
            assert target.hello.firmware_name == "humanoid-core"
            first = target.status.get().cycle_counter
            # The board runs on between requests: its cycles count up in board time.
            deadline = time.monotonic() + 120.0
            while target.status.get().cycle_counter < first + 3:
                assert time.monotonic() < deadline, "the board's cycles did not advance"
            # The body stands on the board's servos meanwhile.
            assert robot.bus_packets[0] > 0 and robot.world.data.time > 0
        assert server.alive, server.failure
    finally:
        server.close()
        robot.close()
