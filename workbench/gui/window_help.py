"""The window's Help menu: the keyboard shortcuts (listed from the actions themselves, so the
list cannot fall behind) and About with the version."""

from __future__ import annotations

from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow, QMessageBox

from workbench import __version__


def add_help_menu(window: QMainWindow) -> dict[str, QAction]:
    menu = window.menuBar().addMenu("&Help")
    shortcuts = QAction("&Keyboard shortcuts", window, shortcut=QKeySequence("F1"))
    shortcuts.triggered.connect(lambda: show_shortcuts(window))
    about = QAction("&About Firmware Workbench", window)
    about.triggered.connect(lambda: show_about(window))
    menu.addAction(shortcuts)
    menu.addAction(about)
    return {"shortcuts": shortcuts, "about": about}


def shortcut_rows(window: QMainWindow) -> list[tuple[str, str]]:
    """(keys, what they do) of every action of the window that has a shortcut."""
    rows = set()
    for action in window.findChildren(QAction):
        keys = action.shortcut().toString(QKeySequence.SequenceFormat.NativeText)
        if keys:
            rows.add((keys, action.text().replace("&", "").rstrip("…")))
    return sorted(rows, key=lambda row: row[1].lower())


def _show(window: QMainWindow, box: QMessageBox) -> QMessageBox:
    box.setModal(False)  # the window goes on working behind it
    box.show()
    window.help_box = box  # type: ignore[attr-defined]  # the one open, for tests and reuse
    return box


def show_shortcuts(window: QMainWindow) -> QMessageBox:
    rows = "".join(f"<tr><td><b>{keys}</b>&nbsp;&nbsp;</td><td>{what}</td></tr>"
                   for keys, what in shortcut_rows(window))
    return _show(window, QMessageBox(QMessageBox.Icon.NoIcon, "Keyboard shortcuts",
                                     f"<table>{rows}</table>",
                                     QMessageBox.StandardButton.Close, window))


def show_about(window: QMainWindow) -> QMessageBox:
    return _show(window, QMessageBox(
        QMessageBox.Icon.Information, "About Firmware Workbench",
        f"<b>Firmware Workbench {__version__}</b><br>A firmware debugger and tuning workbench "
        "for robots: variables from the ELF, live plots, parameters, the protocol log and a "
        "simulated humanoid.", QMessageBox.StandardButton.Close, window))
