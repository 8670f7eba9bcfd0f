"""A connect to a target that is not there leaves the running link as it was."""

from __future__ import annotations

from gui_helpers import ask, free_port, wait_connected

from workbench.model.link_worker import LinkSettings, LinkState


def test_a_refused_connect_keeps_the_simulation_running(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    robot, info = window.bridge.info.robot, window.bridge.info
    before = robot.world.ground_truth().time_s
    refused = f"socket://127.0.0.1:{free_port()}"  # nobody listens there
    window.connect_to(LinkSettings(refused))
    qtbot.waitUntil(lambda: any(refused in w for w in window.warnings), timeout=15000)
    assert window.bridge.state is LinkState.CONNECTED and window.bridge.info is info
    assert window.link_settings.url == sim_url
    assert sim_url in window.target_label.text()
    assert ask(qtbot, window, window.connection.read_path, "fw_led_blink_ms") == 500
    qtbot.waitUntil(lambda: robot.world.ground_truth().time_s > before + 0.2, timeout=5000)
