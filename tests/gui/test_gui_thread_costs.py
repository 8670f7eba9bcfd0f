"""What the window's GUI thread no longer does per action (issue 16: no action over 50 ms).

A drop of a struct's thirty curves sizes the plot's legend once (it was sized once per row,
each sizing walking every row); a new plot takes the plot built ahead while the window was
idle; the tree lays out rows of structs without reading their members (that waits for the
row to be opened); the robot view draws its still backdrop once per size.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from firmware_bridge.native import SIM_LIBRARY
from workbench.gui.plots.plot_panel import PlotPanel
from workbench.gui.plots.plot_view import PlotView
from workbench.gui.robot_view import ProjectionCanvas
from workbench.gui.tree_model import NAME
from workbench.introspect.program import Program
from workbench.model.body_view import View
from workbench.model.link_worker import LinkSettings
from workbench.plots.plot_model import CurveState, PlotState

PATHS = [f"robot_joint_target[{i}]" for i in range(30)]


def test_thirty_curves_dropped_at_once_size_the_legend_once(qtbot, monkeypatch) -> None:
    view = PlotView(PlotState())
    qtbot.addWidget(view)
    view.resize(600, 700)
    view.show()
    sizings = []
    original = pg.LegendItem.updateSize
    monkeypatch.setattr(pg.LegendItem, "updateSize",
                        lambda legend: (sizings.append(legend), original(legend))[1])
    view.adopt(PlotState(curves=[CurveState(path) for path in PATHS]))
    assert len(sizings) == 1
    assert len(view.items) == len(view.legend.items) == 30
    # Sized once, but to fit every row: as high as the rows of its columns together.
    columns = view.legend.layout.columnCount() // 2
    rows = -(-30 // columns)
    row_px = max(label.boundingRect().height() for _, label in view.legend.items)
    assert view.legend.boundingRect().height() >= rows * row_px * 0.9
    sizings.clear()
    view.adopt(PlotState(curves=[CurveState(path) for path in PATHS[:10]]))  # twenty go
    assert len(sizings) == 1 and len(view.legend.items) == 10


def test_a_new_plot_is_the_one_built_ahead_and_another_is_built_after(qtbot) -> None:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(700, 600)
    panel.show()
    panel.spare.prepare()
    qtbot.waitUntil(lambda: panel.spare.view is not None, timeout=5000)
    ahead = panel.spare.view
    view = panel.add_plot(PATHS[:3])
    assert view is ahead and view.state is panel.state.plots[0]
    assert list(view.items) == PATHS[:3] and len(view.legend.items) == 3
    assert view in panel.views and view.isVisible()
    qtbot.waitUntil(lambda: panel.spare.view is not None, timeout=5000)
    assert panel.spare.view is not ahead and not panel.spare.view.items
    xy = panel.add_plot(["x", "y"], xy=True)  # an XY plot is laid out differently: built anew
    assert xy is not panel.spare.view and xy.state.x_path == "x" and list(xy.items) == ["y"]
    panel.shutdown()
    assert panel.spare.view is None


def test_the_tree_lays_out_structs_without_reading_their_members(
        qtbot, window, native_file) -> None:
    program = Program.load(native_file(SIM_LIBRARY), use_cache=False)
    tree = window.tree
    tree.set_program(program)
    model = tree.model
    row = next(r for r in range(model.rowCount())
               if model.index(r, NAME).data() == "balance_state")
    index = model.index(row, NAME)
    tree.view.scrollTo(index)
    tree.view.viewport().repaint()
    QTest.qWait(50)
    item = model.item(index)
    struct = item.node.type.strip()
    assert struct.kind == "struct"
    assert struct.member_list is None, "laying the row out read the struct's members"
    assert model.hasChildren(index)  # it shows an expander all the same
    assert model.rowCount(index) == 0
    # Opened with the keyboard, the row gets its members.
    tree.view.setFocus()
    tree.view.setCurrentIndex(index)
    QTest.keyClick(tree.view, Qt.Key.Key_Right)
    qtbot.waitUntil(lambda: model.rowCount(index) > 0, timeout=5000)
    assert struct.member_list is not None
    names = [model.index(r, NAME, index).data() for r in range(model.rowCount(index))]
    assert names == [m.name for m in struct.members if m.name]
    assert model.rowCount(index) == item.child_count()
    assert tree.view.isExpanded(index)


def test_the_robot_view_draws_its_backdrop_once_per_size(qtbot) -> None:
    canvas = ProjectionCanvas(View.FRONT, "front")
    qtbot.addWidget(canvas)
    canvas.resize(300, 260)
    canvas.show()
    canvas.grab()  # a paint
    first = canvas._backdrop_pixmap
    assert first is not None and first.width() >= 300
    canvas.grab()
    assert canvas._backdrop_pixmap is first
    canvas.resize(320, 260)
    canvas.grab()
    assert canvas._backdrop_pixmap is not first and canvas._backdrop_pixmap.width() >= 320
    # What it shows: the ground's colour above the floor line, the floor line's grey on it.
    image = canvas.grab().toImage()
    assert image.pixelColor(150, 100).name() == "#f4f6f8"
    assert image.pixelColor(150, canvas.height() - 22).name() == "#6b7580"


def test_a_refresh_that_reads_the_same_value_signals_no_change(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    qtbot.waitUntil(lambda: window.bridge.info is not None and window.tree.model.session
                    is not None, timeout=30_000)
    model = window.tree.model
    index = model.index_of_path("fw_led_blink_ms")
    item = model.item(index)
    assert item is not None and item.node is not None
    size = item.node.type.strip().byte_size
    changes: list[object] = []
    model.dataChanged.connect(lambda first, _last, _roles: changes.append(model.item(first)))
    model.apply_values([item], [(250).to_bytes(size, "little")])
    assert changes == [item] and item.text == "250"
    model.apply_values([item], [(250).to_bytes(size, "little")])  # the same: nothing to paint
    assert changes == [item]
    model.apply_values([item], [(125).to_bytes(size, "little")])
    assert changes == [item, item] and item.text == "125"


def test_a_completion_search_cut_short_by_its_budget_goes_on(qtbot, window, sim_url,
                                                             monkeypatch) -> None:
    from workbench.gui import watch_dock
    from workbench.introspect.completion import complete

    # A budget so short that one go of the deep search finds little (a loaded machine, or
    # members read from DWARF for the first time): the later goes find the rest.
    calls: list[int] = []

    def starved(program, text):
        found = complete(program, text, budget_s=0.003)
        calls.append(len(found.paths))
        return found

    monkeypatch.setattr(watch_dock, "complete", starved)
    window.connect_to(LinkSettings(sim_url))
    qtbot.waitUntil(lambda: window.bridge.info is not None and window.watch.program
                    is not None, timeout=30_000)
    panel = window.watch
    qtbot.mouseClick(panel.path_box, Qt.MouseButton.LeftButton)
    qtbot.keyClicks(panel.path_box, "kp")
    wanted = {f"balance_state.pid[{i}].kp" for i in range(3)}
    model = panel.completer.completionModel()
    qtbot.waitUntil(lambda: wanted <= {model.index(r, 0).data() for r in range(model.rowCount())}
                    and panel.completer.popup().isVisible(), timeout=10_000)
    assert len(calls) > 1  # further goes, an event-loop turn each
