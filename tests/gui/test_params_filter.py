"""The Parameters panel's filter: typing ``kp`` leaves the gains, in their groups."""

from __future__ import annotations

from gui_helpers import wait_connected
from PySide6.QtTest import QTest

from workbench.model.link_worker import LinkSettings


def shown_names(table) -> list[str]:
    names = []
    for g in range(table.topLevelItemCount()):
        group = table.topLevelItem(g)
        if group.isHidden():
            continue
        names += [group.child(r).toolTip(0) for r in range(group.childCount())
                  if not group.child(r).isHidden()]
    return names


def test_typing_in_the_filter_leaves_the_matching_parameters(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    params = window.params
    qtbot.waitUntil(lambda: params.row_of("core.led_blink_ms") is not None, timeout=30000)
    everything = shown_names(params.table)
    QTest.keyClicks(params.filter_box, "KP")
    shown = shown_names(params.table)
    assert shown and len(shown) < len(everything)
    assert all("kp" in name.lower() or "kp" in params.row_of(name).text(8).lower()
               for name in shown)
    assert "balance.ankle_pitch.kp" in shown and "core.led_blink_ms" not in shown
    params.filter_box.clear()
    assert shown_names(params.table) == everything
