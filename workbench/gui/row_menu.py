"""The right-click menu of the tree's, the watch list's and the plots' rows: watch, plot,
copy, read, set, show in the tree, for the variables under the pointer (or selected with it).

``attach_row_menus(window)`` gives the tree and the watch list the menu, and the plots' curves
(a legend row or a statistics row) theirs, with "Remove from plot" and the curve's newest
sample as its value. A menu is opened with ``popup`` (not run modally), so the window goes on
refreshing behind it, and kept as ``window.row_menu``. A value set from a menu goes through
the tree's or the watch list's write, so Edit › Undo takes it back like an in-place edit.
"""

from __future__ import annotations

import math
from typing import Any

from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QAbstractItemView, QInputDialog, QMenu

from .watch_model import VALUE as WATCH_VALUE


def attach_row_menus(window: Any) -> None:
    for view in (window.tree.view, window.watch.view):
        view.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        view.customContextMenuRequested.connect(
            lambda pos, v=view: open_row_menu(window, v, pos))
    window.plots.curve_menu_requested.connect(
        lambda plot, path, at: open_curve_menu(window, plot, path, at))


def _rows(window: Any, view: QAbstractItemView, pos: QPoint) -> list[tuple[str, str]]:
    """(path, value text) of the row under ``pos`` and of the others selected with it."""
    under = view.indexAt(pos)
    if not under.isValid():
        return []
    indexes = view.selectionModel().selectedRows() if view.selectionModel() else []
    if under.row() not in {i.row() for i in indexes if i.parent() == under.parent()}:
        indexes = [under.siblingAtColumn(0)]
    rows = []
    for index in indexes:
        if view is window.tree.view:
            item = window.tree.model.item(index)
            if item is not None and item.node is not None:
                rows.append((item.node.path, item.text))
        else:
            entry = window.watch.model.entry(index)
            if entry is not None:
                rows.append((entry.path, window.watch.model.data(
                    index.siblingAtColumn(WATCH_VALUE)) or ""))
    return rows


def open_row_menu(window: Any, view: QAbstractItemView, pos: QPoint) -> QMenu | None:
    rows = _rows(window, view, pos)
    if not rows:
        return None
    paths = [path for path, _ in rows]
    menu = QMenu(view)
    menu.addAction("Add to watch list", lambda: window.watch.model.add_paths(paths))
    menu.addAction("Plot", lambda: _plot(window, paths))
    menu.addAction("Plot in a new plot", lambda: window.plots.add_plot(paths))
    _add_copies(menu, rows)
    if view is window.tree.view:
        menu.addAction("Read now", lambda: window.tree.read_items(
            [window.tree.model.item(view.indexAt(pos))]))
    else:
        menu.addAction("Read now", window.watch.refresh)
        menu.addAction("Show in tree", lambda: show_in_tree(window, paths[0]))
    set_value = menu.addAction("Set value…", lambda: _ask_value(window, view, paths[0]))
    set_value.setEnabled(len(paths) == 1)
    window.row_menu = menu
    menu.popup(view.viewport().mapToGlobal(pos))
    return menu


def _add_copies(menu: QMenu, rows: list[tuple[str, str]]) -> None:
    menu.addSeparator()
    menu.addAction("Copy path", lambda: QGuiApplication.clipboard().setText(
        "\n".join(path for path, _ in rows)))
    menu.addAction("Copy value", lambda: QGuiApplication.clipboard().setText(
        "\n".join(value for _, value in rows)))
    menu.addSeparator()


def open_curve_menu(window: Any, plot: Any, path: str, at: QPoint) -> QMenu:
    """The menu of one curve: of its legend row in ``plot`` (a ``PlotView``), or of its row
    in the statistics table (``plot`` ``None``: "Remove from plot" takes it off every plot)."""
    panel = window.plots
    latest = panel.store.value_at(path, math.inf)
    menu = QMenu(panel)
    menu.addAction("Add to watch list", lambda: window.watch.model.add_paths([path]))
    menu.addAction("Plot in a new plot", lambda: panel.add_plot([path]))
    _add_copies(menu, [(path, "" if latest is None else f"{latest:.7g}")])
    menu.addAction("Read now", lambda: _read_now(window, path))
    menu.addAction("Set value…", lambda: _ask_value(window, window.tree.view, path))
    menu.addAction("Show in tree", lambda: show_in_tree(window, path))
    menu.addSeparator()
    menu.addAction("Remove from plot", lambda: panel.remove_path(path, plot))
    window.row_menu = menu
    menu.popup(at)
    return menu


def _read_now(window: Any, path: str) -> None:
    def finished(result: Any, error: BaseException | None) -> None:
        if error is not None:
            window.show_message(f"{path}: not read: {error}")
            return
        session = window.tree.model.session
        window.show_message(f"{path} = {session.format(path, result) if session else result}")

    window.connection.read_path(path, finished)


def _plot(window: Any, paths: list[str]) -> None:
    """Into the first plot if there is one (a new plot otherwise)."""
    if window.plots.views:
        window.plots.add_to_plot(window.plots.views[0], paths)
    else:
        window.plots.add_plot(paths)


def _ask_value(window: Any, view: QAbstractItemView, path: str) -> None:
    text, ok = QInputDialog.getText(window, "Set value", f"New value of {path}:")
    if ok and text.strip():
        target = window.tree if view is window.tree.view else window.watch
        target.write(path, text.strip())


def show_in_tree(window: Any, path: str) -> None:
    """Show the object's own row in the tree, selected: the search at any depth finds a
    member or element as it finds a variable."""
    name = path.strip("(*)")
    window.docks["tree"].raise_()
    window.tree.search.setText(name)
    window.tree.model.set_filter(name)  # at once, not after the search box's delay
    index = window.tree.model.reveal(name)
    if index.isValid():
        window.tree.view.setCurrentIndex(index)
        window.tree.view.scrollTo(index)
