"""The body's state in the robot view and the window's one push unit.

FALLEN shows while the body lies fallen, not for as long as the simulation remembers a fall;
the command bar and the tuning dock ask for a push in the same unit (N·s), and the default
push is a shove the standing robot catches, not a knock-down.
"""

from __future__ import annotations

import dataclasses

from gui_helpers import wait_connected
from PySide6.QtCore import Qt

from workbench.gui.robot_view import truth_text
from workbench.model.body_view import is_down
from workbench.model.link_worker import LinkSettings


def test_fallen_follows_the_body_not_the_memory_of_a_fall(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view = window.robot_view
    qtbot.waitUntil(lambda: view.truth is not None, timeout=5000)
    standing = view.truth
    # The simulation's flag after a fall and a stand-up: set until a reset, the body upright.
    got_up = dataclasses.replace(standing, fallen=True, impact_time_s=standing.time_s,
                                 fall_time_s=standing.time_s)
    assert "FALLEN" not in truth_text(got_up) and "upright" in truth_text(got_up)
    lying = dataclasses.replace(got_up, tilt_deg=88.0)
    assert "FALLEN" in truth_text(lying)


def test_the_default_push_is_a_shove_in_the_same_unit_everywhere(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    bar, tuning, view = window.commands, window.tuning, window.robot_view
    assert bar.push_strength.suffix() == tuning.push_impulse.suffix() == " N·s"
    assert bar.push_strength.value() == tuning.push_impulse.value()
    qtbot.waitUntil(lambda: view.truth is not None, timeout=5000)
    world = window.bridge.info.robot.world
    button = bar.buttons["Push"]
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton, pos=button.rect().center())
    qtbot.waitUntil(lambda: world.active_push is not None, timeout=5000)
    pushed_at = view.truth.time_s
    worst = 0.0
    while view.truth.time_s < pushed_at + 3.0:  # three seconds of the body's own time
        qtbot.waitUntil(lambda t=view.truth.time_s: view.truth.time_s > t, timeout=5000)
        worst = max(worst, view.truth.tilt_deg)
        assert not is_down(view.truth), f"the default push felled the robot ({worst:.0f}°)"
    assert worst > 0.5  # it was pushed: the body moved
