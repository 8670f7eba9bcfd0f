"""The window against the simulated robot: layout, drag to the watch list, edits, refusals."""

from __future__ import annotations

from typing import Any

from gui_helpers import ask, wait_connected
from PySide6.QtCore import QModelIndex, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QLineEdit

from workbench.gui.tree_model import ADDRESS as TREE_ADDRESS
from workbench.gui.tree_model import TYPE as TREE_TYPE
from workbench.gui.tree_model import VALUE as TREE_VALUE
from workbench.gui.var_mime import PATHS_MIME
from workbench.gui.watch_model import VALUE as WATCH_VALUE
from workbench.gui.window_sessions import LAYOUT_VERSION
from workbench.model.link_worker import LinkSettings

LEFT = Qt.DockWidgetArea.LeftDockWidgetArea
TOP = Qt.DockWidgetArea.TopDockWidgetArea
BOTTOM = Qt.DockWidgetArea.BottomDockWidgetArea


def read_on_target(qtbot, win, path: str) -> Any:
    """Read ``path`` through the window's own link, independently of any view."""
    return ask(qtbot, win, win.connection.read_path, path)


def test_default_layout_gives_the_plots_the_work_area_and_docks_close_and_reopen(
        window) -> None:
    areas = {name: window.dockWidgetArea(dock) for name, dock in window.docks.items()}
    assert areas["commands"] == TOP
    assert areas["tree"] == areas["watch"] == LEFT
    assert areas["log"] == areas["robot"] == BOTTOM
    assert window.centralWidget() is window.work_area
    assert window.work_area.currentWidget().widget() is window.plots
    tabs = [window.work_area.tabText(i) for i in range(window.work_area.count())]
    assert tabs == ["Plots", "Parameters", "Tuning"]
    top = {name: window.docks[name].geometry().top() for name in ("commands", "tree", "watch")}
    assert top["commands"] < top["tree"] < top["watch"]
    assert window.work_area.geometry().bottom() < window.docks["log"].geometry().top()

    toggle = window.docks["log"].toggleViewAction()
    toggle.trigger()
    assert not window.docks["log"].isVisible()
    toggle.trigger()
    assert window.docks["log"].isVisible()

    window.addDockWidget(LEFT, window.docks["log"])
    saved = window.saveState(LAYOUT_VERSION)
    window.reset_layout()
    assert window.dockWidgetArea(window.docks["log"]) == BOTTOM
    window.restoreState(saved, LAYOUT_VERSION)
    assert window.dockWidgetArea(window.docks["log"]) == LEFT


def test_drag_struct_from_tree_to_watch_list_and_values_refresh(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    tree = window.tree.model
    index = tree.index_of_path("sched_stats")
    assert index.isValid()
    mime = tree.mimeData([index])
    assert mime.hasFormat(PATHS_MIME)

    watch = window.watch.model
    assert watch.canDropMimeData(mime, Qt.DropAction.CopyAction, -1, -1, watch.index(0, 0))
    assert watch.dropMimeData(mime, Qt.DropAction.CopyAction, -1, -1, watch.index(0, 0))
    paths = [e.path for e in watch.watch.entries]
    assert "sched_stats.cycle_counter" in paths and "sched_stats.overruns" in paths
    row = paths.index("sched_stats.cycle_counter")

    def counter() -> int:
        text = watch.data(watch.index(row, WATCH_VALUE))
        return int(text) if text and text.isdigit() else -1

    qtbot.waitUntil(lambda: counter() > 0, timeout=5000)
    first = counter()
    qtbot.waitUntil(lambda: counter() > first, timeout=5000)  # it keeps refreshing
    entry = watch.watch.entries[row]
    assert entry.minimum is not None and entry.maximum is not None
    assert entry.minimum <= first < entry.maximum


def test_tree_shows_run_time_addresses_of_the_attached_target(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    model = window.tree.model
    node = model.item(model.index_of_path("fw_led_blink_ms")).node
    session = window.bridge.info.session
    bias, run_time = session.bias, session.runtime_address(node)
    assert bias != 0  # the simulated firmware is a shared library loaded where the OS chose
    index = model.index_of_path("fw_led_blink_ms")
    assert model.data(index.siblingAtColumn(TREE_ADDRESS)) == f"0x{run_time:x}"
    tip = model.data(index.siblingAtColumn(TREE_ADDRESS), Qt.ItemDataRole.ToolTipRole)
    assert f"ELF 0x{node.address:x}" in tip


def test_tree_edit_through_the_editor_writes_and_reads_back(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view, model = window.tree.view, window.tree.model
    index = model.index_of_path("fw_led_blink_ms").siblingAtColumn(TREE_VALUE)
    assert model.flags(index) & Qt.ItemFlag.ItemIsEditable
    view.scrollTo(index)
    view.setCurrentIndex(index)
    view.edit(index)
    editor = view.findChild(QLineEdit, None)
    qtbot.waitUntil(lambda: view.indexWidget(index) is not None or
                    any(isinstance(w, QLineEdit) and w.isVisible()
                        for w in view.viewport().findChildren(QLineEdit)), timeout=2000)
    editor = next(w for w in view.viewport().findChildren(QLineEdit) if w.isVisible())
    editor.setText("0x123")
    QTest.keyClick(editor, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: model.data(index) == "291", timeout=5000)
    assert read_on_target(qtbot, window, "fw_led_blink_ms") == 0x123


def test_invalid_and_read_only_edits_are_refused_with_a_message(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    model = window.tree.model
    before = read_on_target(qtbot, window, "fw_led_blink_ms")
    index = model.index_of_path("fw_led_blink_ms").siblingAtColumn(TREE_VALUE)
    model.setData(index, "banana")
    assert "not an integer" in window.tree.status.text()
    assert "not written" in window.tree.status.text()
    model.setData(index, "70000")
    assert "out of range" in window.tree.status.text()
    assert read_on_target(qtbot, window, "fw_led_blink_ms") == before

    identity = model.index_of_path("fw_identity")
    assert identity.isValid()
    window.tree.view.expand(identity)
    qtbot.waitUntil(lambda: model.rowCount(identity) > 0, timeout=2000)
    child = model.index(0, TREE_VALUE, identity)
    assert not model.flags(child) & Qt.ItemFlag.ItemIsEditable  # .rodata: not editable


def test_watch_list_edit_in_place_writes_and_reads_back(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    window.watch.path_box.setText("fw_cycle_warn_fraction")
    window.watch.add_typed()
    watch = window.watch.model
    assert [e.path for e in watch.watch.entries] == ["fw_cycle_warn_fraction"]
    index = watch.index(0, WATCH_VALUE)
    qtbot.waitUntil(lambda: watch.watch.entries[0].value is not None, timeout=5000)
    watch.setData(index, "0.25")
    qtbot.waitUntil(lambda: watch.data(index) == "0.25", timeout=5000)
    assert read_on_target(qtbot, window, "fw_cycle_warn_fraction") == 0.25

    watch.setData(index, "fast")
    assert "not a number" in window.watch.status.text()
    assert read_on_target(qtbot, window, "fw_cycle_warn_fraction") == 0.25

    watch.setData(watch.index(0, 2), "hex")  # display format
    assert watch.watch.entries[0].fmt == "hex"
    window.watch.path_box.setText("no_such_variable")
    window.watch.add_typed()
    assert "no variable named" in window.watch.status.text()
    assert len(watch.watch.entries) == 1


def test_watch_list_reorder_remove_and_formats(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel, watch = window.watch, window.watch.model
    watch.add_paths(["fw_led_blink_ms", "fw_warn_overruns", "sched_stats.overruns"])
    qtbot.waitUntil(lambda: all(e.value is not None for e in watch.watch.entries), timeout=5000)
    panel.view.selectRow(0)
    panel.move_selected(1)
    assert [e.path for e in watch.watch.entries][:2] == ["fw_warn_overruns", "fw_led_blink_ms"]
    value = watch.index(1, WATCH_VALUE)
    assert watch.data(value) == "500"
    for fmt, text in (("hex", "0x01f4"), ("binary", "0b0000000111110100"), ("decimal", "500")):
        watch.setData(watch.index(1, 2), fmt)
        assert watch.data(value) == text
    watch.setData(watch.index(1, 3), "0.001")  # scale: ms → s
    watch.setData(watch.index(1, 5), "s")
    assert watch.data(value) == "0.5" and watch.data(watch.index(1, 5)) == "s"
    watch.setData(watch.index(1, 3), "lots")
    assert "not a number" in panel.status.text()
    panel.view.selectRow(2)
    panel.remove_selected()
    assert [e.path for e in watch.watch.entries] == ["fw_warn_overruns", "fw_led_blink_ms"]


def expand_path(qtbot, view, model, path: str) -> QModelIndex:
    """Expand ``path``'s row (fetched already, or top-level) and return its index."""
    qtbot.waitUntil(lambda: model.index_of_path(path).isValid(), timeout=5000)
    index = model.index_of_path(path)
    view.expand(index)
    return index


def test_a_pointer_row_expands_to_the_object_it_points_to(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view, model = window.tree.view, window.tree.model
    expand_path(qtbot, view, model, "param_table")
    qtbot.waitUntil(lambda: model.index_of_path("param_table[0]").isValid(), timeout=5000)
    pointer = model.index_of_path("param_table[0]")
    assert model.hasChildren(pointer)  # a followable pointer shows an expander before any read
    view.expand(pointer)
    # The registry's first entry: a param_def_t in the firmware's constant data.
    entry = expand_path(qtbot, view, model, "(*param_table[0])")
    assert model.data(entry) == "*param_table[0]"
    assert model.data(entry.siblingAtColumn(TREE_TYPE)) == "const param_def_t"
    qtbot.waitUntil(lambda: model.index_of_path("(*param_table[0]).name").isValid(),
                    timeout=5000)
    name_row = model.index_of_path("(*param_table[0]).name")
    assert model.hasChildren(name_row)  # a pointer found through a pointer follows too
    name = read_on_target(qtbot, window, "(*param_table[0]).name")
    assert isinstance(name, int) and name != 0

    view.collapse(pointer)  # forgotten: the pointer may point elsewhere when opened again
    assert model.rowCount(pointer) == 0
    view.expand(pointer)
    qtbot.waitUntil(lambda: model.rowCount(pointer) == 1, timeout=5000)


def test_a_null_pointer_row_says_so_instead_of_a_child(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view, model = window.tree.view, window.tree.model
    used = int(read_on_target(qtbot, window, "param_n"))
    expand_path(qtbot, view, model, "param_table")
    path = f"param_table[{used}]"  # the first unused slot of the registry: NULL
    pointer = expand_path(qtbot, view, model, path)
    qtbot.waitUntil(lambda: model.rowCount(pointer) == 1, timeout=5000)
    assert "NULL" in model.data(model.index(0, TREE_VALUE, pointer))
