"""The command bar builds its groups a few per turn of the event loop: the first with the
connect itself, no event builds more than ``GROUPS_PER_TURN``, and at the end the bar holds
what it held when built in one go; a new connect (or a disconnect) while groups are still
coming starts over."""

from __future__ import annotations

import time

from PySide6.QtWidgets import QGroupBox

from workbench.gui.command_dock import (
    GROUP_ORDER,
    GROUPS_PER_TURN,
    OFFERED_ELSEWHERE,
    CommandPanel,
)
from workbench.model.commands import available
from workbench.model.records import Capability

ALL = Capability(sum(int(c) for c in Capability))


class Link:
    def __init__(self) -> None:
        self.asked: list[object] = []

    def special_actions(self, done) -> None:
        self.asked.append(done)


class Bridge:
    def __init__(self) -> None:
        self.connection = Link()


def titles(panel: CommandPanel) -> list[str]:
    return [box.title() for box in panel._boxes if isinstance(box, QGroupBox)]


def test_the_groups_come_one_per_event_and_end_as_a_whole_bar(qtbot, monkeypatch) -> None:
    bridge = Bridge()
    panel = CommandPanel(bridge)
    qtbot.addWidget(panel)
    panel.resize(1300, panel.height())
    panel.show()
    groups: list[int] = []  # the groups there after each event that built some
    cpu_s: list[float] = []
    step = panel._build_next

    def timed_step() -> None:
        started = time.thread_time()
        step()
        cpu_s.append(time.thread_time() - started)
        groups.append(len(panel._boxes))

    panel._build_timer.timeout.disconnect()
    panel._build_timer.timeout.connect(timed_step)
    started = time.thread_time()
    panel.set_capabilities(ALL)
    cpu_s.append(time.thread_time() - started)
    groups.append(len(panel._boxes))
    assert groups == [GROUPS_PER_TURN] and panel.building()  # the bar answers at once
    qtbot.waitUntil(lambda: not panel.building(), timeout=5000)

    wanted = [spec.label for spec in available(ALL) if spec.label not in OFFERED_ELSEWHERE]
    assert all(label in panel.buttons for label in wanted)
    assert {"Walk", "Play", "Head path", "Push", "pad stop"} <= set(panel.buttons)
    assert titles(panel) == [t for t in GROUP_ORDER if t in titles(panel)] and \
        len(titles(panel)) == len(GROUP_ORDER)
    assert set(panel.sliders) == {"vx", "vy", "vyaw"}
    assert len(bridge.connection.asked) == 1  # the special actions asked for, once
    steps = [b - a for a, b in zip([0, *groups], groups, strict=False)]
    assert max(steps) <= GROUPS_PER_TURN and groups[-1] == len(GROUP_ORDER)
    # One event's cost against the whole bar's in the same run: in one go it was all of it.
    assert max(cpu_s) < 0.5 * sum(cpu_s)


def test_a_disconnect_or_new_connect_while_building_starts_over(qtbot) -> None:
    bridge = Bridge()
    panel = CommandPanel(bridge)
    qtbot.addWidget(panel)
    panel.show()
    panel.set_capabilities(ALL)
    assert panel.building()
    panel.set_capabilities(None)
    assert not panel.building() and not panel._boxes and panel.placeholder.isVisibleTo(panel)
    qtbot.wait(20)
    assert not panel._boxes and not panel.buttons  # nothing more came after the disconnect

    memory_only = Capability(0)
    panel.set_capabilities(ALL)
    panel.set_capabilities(memory_only)  # another target, before the first bar was built
    qtbot.waitUntil(lambda: not panel.building(), timeout=5000)
    assert not titles(panel) and len(panel._boxes) == 1  # just the memory-only note
    assert not bridge.connection.asked
