"""The right-click menu of the tree's and the watch list's rows: watch, plot, copy, read, set,
show in the tree, for the variables under the pointer (or selected with it).

``attach_row_menus(window)`` gives both views the menu; it is opened with ``popup`` (not run
modally), so the window goes on refreshing behind it, and kept as ``window.row_menu``.
"""

from __future__ import annotations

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
    menu.addSeparator()
    menu.addAction("Copy path", lambda: QGuiApplication.clipboard().setText("\n".join(paths)))
    menu.addAction("Copy value", lambda: QGuiApplication.clipboard().setText(
        "\n".join(value for _, value in rows)))
    menu.addSeparator()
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
    index = window.tree.model.index_of_path(name)
    if index.isValid():
        window.tree.view.setCurrentIndex(index)
        window.tree.view.scrollTo(index)
