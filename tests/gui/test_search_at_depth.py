"""Search reaches members and elements at any depth (issue 16, defect 4), typed with real keys:
the tree's search box lists ``balance_state.pid[0].kp`` for ``kp`` with its value read from
the target; the watch list's completion offers the members after a ``.`` and deep matches of a
word, and picking one from the pop-up with the keyboard adds it."""

from __future__ import annotations

from gui_helpers import wait_connected
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from test_row_menus import right_click

from workbench.gui.tree_model import NAME, VALUE
from workbench.model.link_worker import LinkSettings

KP = [f"balance_state.pid[{i}].kp" for i in range(6)]


def shown_rows(model) -> list[str]:
    return [model.data(model.index(row, NAME)) for row in range(model.rowCount())]


def test_the_tree_search_finds_members_at_any_depth_and_reads_them(qtbot, window,
                                                                  sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    tree = window.tree
    qtbot.mouseClick(tree.search, Qt.MouseButton.LeftButton)
    qtbot.keyClicks(tree.search, "kp")
    # The lazy search lists its finds slice by slice, in the program's order: wait for all
    # that this test looks at, not only the first ones (a loaded machine ends a slice sooner).
    wanted = {*KP, "attitude_state.kp"}
    qtbot.waitUntil(lambda: wanted <= set(shown_rows(tree.model)), timeout=10_000)
    rows = shown_rows(tree.model)
    assert "attitude_state.kp" in rows
    assert all(row.endswith("kp") for row in rows), rows
    qtbot.waitUntil(lambda: tree.found.isVisible() and tree.found.text() == f"{len(rows)} found",
                    timeout=5000)
    # The value column of a hit is read from the target like any row.
    index = tree.model.index(rows.index(KP[0]), VALUE)
    qtbot.waitUntil(lambda: tree.model.data(index) not in (None, ""), timeout=10_000)
    float(tree.model.data(index))

    # A whole path narrows to that one object; clearing the box brings every variable back.
    tree.search.clear()
    qtbot.keyClicks(tree.search, "pid[2].kp")
    qtbot.waitUntil(lambda: shown_rows(tree.model) == [KP[2]], timeout=10_000)
    tree.search.clear()
    qtbot.waitUntil(lambda: "balance_state" in shown_rows(tree.model), timeout=10_000)
    assert not tree.found.isVisible()


def completion_rows(panel) -> list[str]:
    model = panel.completer.completionModel()
    return [model.index(row, 0).data() for row in range(model.rowCount())]


def test_the_watch_completion_offers_members_and_deep_matches(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel = window.watch
    qtbot.mouseClick(panel.path_box, Qt.MouseButton.LeftButton)
    qtbot.keyClicks(panel.path_box, "balance_state.pid[1].")
    popup = panel.completer.popup()
    qtbot.waitUntil(popup.isVisible, timeout=5000)
    offered = completion_rows(panel)
    assert "balance_state.pid[1].kp" in offered and "balance_state.pid[1].kd" in offered
    assert all(row.startswith("balance_state.pid[1].") for row in offered)

    panel.path_box.clear()
    qtbot.keyClicks(panel.path_box, "kp")
    qtbot.waitUntil(lambda: set(KP) <= set(completion_rows(panel)) and popup.isVisible(),
                    timeout=5000)
    # Down to the first offer, Enter: the path box takes it, Enter again adds it.
    wanted = completion_rows(panel)[0]
    QTest.keyClick(popup, Qt.Key.Key_Down)
    QTest.keyClick(popup, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: panel.path_box.text() == wanted, timeout=3000)
    QTest.keyClick(panel.path_box, Qt.Key.Key_Return)
    entries = panel.model.watch.entries
    qtbot.waitUntil(lambda: [e.path for e in entries] == [wanted], timeout=3000)
    qtbot.waitUntil(lambda: entries[0].value is not None, timeout=10_000)


def test_show_in_tree_selects_a_member_s_own_row(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    watch = window.watch
    watch.model.add_paths([KP[2]])
    actions = right_click(qtbot, window, watch.view, watch.model.index(0, 0))
    actions["Show in tree"].trigger()
    current = window.tree.model.item(window.tree.view.currentIndex())
    assert current is not None and current.node.path == KP[2]
    assert window.tree.search.text() == KP[2]
