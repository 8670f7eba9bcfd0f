"""A recording opened offline: its plots, its variables and log at the cursor, an overlay.

``RecordingWindow`` shows one recording (a segment of it: each connection is one) in
``OfflinePlots``, the live plot panel fed from the file: the same plots, XY plots, A/B cursors,
statistics and trigger (here: find the next edge). Beside it, the recorded variables with
their values at cursor A (double-click or drag one onto a plot), and the log lines, commands
and events with the one at cursor A selected. *Overlay recording…* adds a second recording on
the same time axis, shifted so that a mark of both (by default the first push) coincides; its
variables are named ``B: path`` and the curves already plotted get their ``B:`` twins. The
file's facts (firmware, build-id, URL, start) are in the window's title and info line.
"""

from __future__ import annotations

import bisect
from pathlib import Path
from typing import Any

import numpy as np
from PySide6.QtCore import QMimeData, QSize, Qt
from PySide6.QtGui import QAction, QDragEnterEvent, QDropEvent, QPainter, QPaintEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDockWidget,
    QFileDialog,
    QInputDialog,
    QLabel,
    QListWidget,
    QMainWindow,
    QSizePolicy,
    QToolBar,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from workbench.gui.var_mime import paths_to_mime
from workbench.record import Recording, open_recording
from workbench.record.overlay import Layer, Mark, find_mark, marks, overlay_store
from workbench.record.pyramid import column_arrays
from workbench.record.reader import NotARecording

from .offline_plots import OfflinePlots

DEFAULT_CURVES = 8  # curves of the first plot when a recording opens
ALIGN_DEFAULT = "push"
PATH_ROLE = Qt.ItemDataRole.UserRole


class _VariableTree(QTreeWidget):
    """The recorded variables; dragging rows carries their keys as the plots' paths."""

    def mimeData(self, items: Any) -> QMimeData:
        keys = [item.data(0, PATH_ROLE) for item in items if item.data(0, PATH_ROLE)]
        return paths_to_mime(keys)


class _Caption(QWidget):
    """One line of text that changes at every cursor step: a ``QLabel`` asks its layout (and
    the dock's, and the window's) to lay out again each time its text changes; this one
    only repaints itself, one line high, as wide as it is given (the text elided)."""

    def __init__(self, text: str = "") -> None:
        super().__init__()
        self._text = text
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)

    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:
        if text != self._text:
            self._text = text
            self.update()

    def sizeHint(self) -> QSize:
        metrics = self.fontMetrics()
        return QSize(metrics.horizontalAdvance(self._text), metrics.height() + 2)

    def paintEvent(self, _event: QPaintEvent) -> None:
        painter = QPainter(self)
        text = self.fontMetrics().elidedText(self._text, Qt.TextElideMode.ElideRight,
                                             self.width())
        painter.drawText(self.rect(), int(Qt.AlignmentFlag.AlignLeft
                                          | Qt.AlignmentFlag.AlignVCenter), text)


def recording_urls(mime: QMimeData) -> list[str]:
    """The local ``.mcap`` files a drop carries."""
    return [url.toLocalFile() for url in mime.urls()
            if url.isLocalFile() and url.toLocalFile().lower().endswith(".mcap")]


class RecordingWindow(QMainWindow):
    def __init__(self, recording: Recording, *, segment: int = 0,
                 paths: list[str] | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose, False)
        self.recording = recording
        self.layers = [Layer(recording, segment)]
        self.resize(1400, 900)
        self.setAcceptDrops(True)
        self.plots = OfflinePlots(recording.store(segment), recording.span(segment))
        self.setCentralWidget(self.plots)
        self.marks: list[Mark] = []
        self.mark_times: list[float] = []
        self._value_items: list[tuple[QTreeWidgetItem, str]] = []  # (row, store key)
        # The rows by the times they share (a stream's channels have one time array): one
        # binary search per array at each cursor step; built for the store they were read from.
        self._value_groups: tuple[object, list[tuple[np.ndarray, list[Any]]]] | None = None
        self._shown_mark = -1
        self._build()
        self._fill()
        first = list(recording.variables)[:DEFAULT_CURVES] if paths is None else paths
        if first:
            self.plots.add_plot(first)
        self.plots.show_all()
        self.plots.set_cursors(True)

    # ----- construction -----
    def _build(self) -> None:
        meta = self.recording.metadata.get("workbench.recording", {})
        firmware = " ".join(x for x in (meta.get("firmware_name", ""),
                                        meta.get("firmware_version", "")) if x)
        self.setWindowTitle(f"Recording {self.recording.path.name}"
                            + (f" — {firmware}" if firmware else ""))
        bar = QToolBar("Recording", self)
        bar.setObjectName("toolbar-recording")
        self.segment_box = QComboBox()
        for k in range(len(self.recording.segments)):
            self.segment_box.addItem(f"segment {k + 1} of {len(self.recording.segments)}")
        self.segment_box.setCurrentIndex(self.layers[0].segment)
        self.segment_box.setVisible(len(self.recording.segments) > 1)
        self.segment_box.currentIndexChanged.connect(self.show_segment)
        show_all = QAction("Show all", self)
        show_all.triggered.connect(self.plots.show_all)
        self.overlay_action = QAction("Overlay recording…", self)
        self.overlay_action.triggered.connect(self._overlay_dialog)
        bar.addAction(show_all)
        bar.addAction(self.overlay_action)
        bar.addWidget(self.segment_box)
        self.info = QLabel()
        bar.addWidget(self.info)
        self.addToolBar(bar)

        self.tree = _VariableTree()
        self.tree.setHeaderLabels(["variable", "at A", "unit", "C type"])
        self.tree.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.tree.setDragEnabled(True)
        self.tree.setDragDropMode(QAbstractItemView.DragDropMode.DragOnly)
        self.tree.itemDoubleClicked.connect(self._double_clicked)
        self.tree.setColumnWidth(0, 200)
        self.tree.setColumnWidth(1, 80)
        self.tree.setColumnWidth(2, 40)
        self.log_label = _Caption("log at A")
        self.log_list = QListWidget()
        self.log_list.setStyleSheet("font-family: monospace; font-size: 9pt;")
        self.log_list.itemDoubleClicked.connect(self._go_to_mark)
        log_box = QWidget()
        layout = QVBoxLayout(log_box)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.log_label)
        layout.addWidget(self.log_list)
        areas = Qt.DockWidgetArea
        for name, title, widget, area in (
                ("variables", "Recorded variables", self.tree, areas.LeftDockWidgetArea),
                ("log", "Log at the cursor", log_box, areas.BottomDockWidgetArea)):
            dock = QDockWidget(title, self)
            dock.setObjectName(f"dock-recording-{name}")
            dock.setWidget(widget)
            self.addDockWidget(area, dock)
            if name == "variables":  # the values at A in view, beside the names
                self.resizeDocks([dock], [380], Qt.Orientation.Horizontal)
        self.plots.cursorMoved.connect(self.at_cursor)
        self.plots.message.connect(lambda text: self.statusBar().showMessage(text, 8000))

    def _fill(self) -> None:
        """The tree and the log from the layers shown."""
        self.tree.clear()
        self.marks = []
        self._value_items = []
        self._value_groups = None
        for layer in self.layers:
            rec = layer.recording
            top = QTreeWidgetItem([f"{layer.prefix or ''}{rec.path.name}"
                                   + (f" (shifted {layer.shift_s:+.3f} s)" if layer.shift_s
                                      else ""), "", "", ""])
            self.tree.addTopLevelItem(top)
            for path, var in rec.variables.items():
                item = QTreeWidgetItem([path, "", var.unit, var.c_type])
                item.setData(0, PATH_ROLE, layer.prefix + path)
                top.addChild(item)
                self._value_items.append((item, layer.prefix + path))
            top.setExpanded(True)
            self.marks += [Mark(m.t + layer.shift_s, m.kind, m.name,
                                (f"[{layer.prefix.strip(': ')}] " if layer.prefix else "")
                                + m.text)
                           for m in marks(rec, layer.segment, logs=True)]
        self.marks.sort(key=lambda m: m.t)
        self.mark_times = [m.t for m in self.marks]
        self._shown_mark = -1
        self.log_list.clear()
        self.log_list.addItems([m.label() for m in self.marks])
        rec = self.recording
        meta = rec.metadata.get("workbench.recording", {})
        t0, t1 = rec.span(self.layers[0].segment)
        self.info.setText(
            f"  {rec.path.name}: {len(rec.variables)} variables, {t1 - t0:.1f} s, "
            f"{len(rec.logs)} log lines, {len(rec.commands)} commands"
            + ("" if rec.complete else " — cut short (read up to its last whole chunk)")
            + (f"; {meta['url']}" if meta.get("url") else "")
            + (f", build {meta['build_id'][:12]}" if meta.get("build_id") else ""))

    # ----- the cursor -----
    def value_rows(self) -> dict[str, str]:
        """Each variable's text in the tree (key -> value at cursor A), for tests."""
        out = {}
        for i in range(self.tree.topLevelItemCount()):
            top = self.tree.topLevelItem(i)
            for k in range(top.childCount()):
                item = top.child(k)
                out[item.data(0, PATH_ROLE)] = item.text(1)
        return out

    def at_cursor(self, t: float) -> None:
        """Show the values and the log at cursor A (target time ``t``): a binary search per
        variable on the recording's columns, a row's text set only when it changed, the log
        list moved only when another line is the one at A."""
        for times, rows in self._groups():
            i = int(np.searchsorted(times, t, "right")) - 1
            for item, values in rows:
                text = "" if i < 0 else f"{float(values[i]):.6g}"
                if item.text(1) != text:
                    item.setText(1, text)
        store = self.plots.store
        for item, key in self._other_items:
            value = store.value_at(key, t)
            text = "" if value is None else f"{value:.6g}"
            if item.text(1) != text:
                item.setText(1, text)
        shown = bisect.bisect_right(self.mark_times, t + 1e-12)
        self.log_label.setText(f"log at A = {t:.3f} s: {shown} of {len(self.marks)} lines "
                               "before it")
        if shown == self._shown_mark:
            return
        self._shown_mark = shown
        if shown:
            self.log_list.setCurrentRow(shown - 1)
            self.log_list.scrollToItem(self.log_list.item(shown - 1),
                                       QAbstractItemView.ScrollHint.PositionAtCenter)
        else:
            self.log_list.clearSelection()

    def _groups(self) -> list[tuple[np.ndarray, list[Any]]]:
        """The value rows by their columns' time arrays (the rows whose channel is not a
        column of the store, if any, in ``_other_items``: looked up one by one)."""
        store = self.plots.store
        if self._value_groups is not None and self._value_groups[0] is store:
            return self._value_groups[1]
        groups: dict[int, tuple[np.ndarray, list[Any]]] = {}
        self._other_items: list[tuple[QTreeWidgetItem, str]] = []
        for item, key in self._value_items:
            arrays = column_arrays(store, key)
            if arrays is None or not len(arrays[0]):
                self._other_items.append((item, key))
                continue
            times, values = arrays
            groups.setdefault(id(times), (times, []))[1].append((item, values))
        self._value_groups = (store, list(groups.values()))
        return self._value_groups[1]

    def _go_to_mark(self, item: Any) -> None:
        mark = self.marks[self.log_list.row(item)]
        window = self.plots.visible_window() or self.plots.span()
        half = (window[1] - window[0]) / 2
        self.plots.show_range(mark.t - half, mark.t + half)
        cursors = self.plots.cursor_positions() or (mark.t, mark.t)
        self.plots.set_cursor_positions(mark.t, cursors[1])

    def _double_clicked(self, item: QTreeWidgetItem, _column: int) -> None:
        key = item.data(0, PATH_ROLE)
        if not key:
            return
        views = [v for v in self.plots.views if not v.state.xy]
        if views:
            self.plots.add_to_plot(views[0], [key])
        else:
            self.plots.add_plot([key])

    # ----- segments and overlays -----
    def show_segment(self, segment: int) -> None:
        self.layers = [Layer(self.recording, segment)]
        self.plots.set_store(self.recording.store(segment), self.recording.span(segment))
        self._fill()
        self.plots.show_all()

    def common_marks(self, other: Recording) -> list[str]:
        """The names of the marks both recordings have (what they can be aligned at)."""
        mine = {m.name for m in marks(self.recording, self.layers[0].segment)}
        return sorted(mine & {m.name for m in marks(other, 0)})

    def overlay(self, other: Recording, at: str = ALIGN_DEFAULT, *, segment: int = 0,
                prefix: str = "B: ") -> float:
        """Put ``other`` on this time axis, its first ``at`` mark on ours; the shift (s).
        ``ValueError`` when one of the two has no such mark."""
        base = self.layers[0]
        mine = find_mark(marks(self.recording, base.segment), at)
        theirs = find_mark(marks(other, segment), at)
        if mine is None or theirs is None:
            whose = self.recording.path.name if mine is None else other.path.name
            raise ValueError(f"{whose} has no {at!r} to align at")
        shift = mine.t - theirs.t
        self.layers = [base, Layer(other, segment, prefix, shift)]
        t0, t1 = self.recording.span(base.segment)
        u0, u1 = other.span(segment)
        self.plots.set_store(overlay_store(self.layers), (min(t0, u0 + shift),
                                                          max(t1, u1 + shift)))
        for view in self.plots.views:
            twins = [prefix + c.path for c in view.state.curves
                     if not c.path.startswith(prefix) and c.path in other.variables]
            if twins:
                self.plots.add_to_plot(view, twins)
        self._fill()
        self.plots._redraw_now()
        self.statusBar().showMessage(f"{other.path.name} overlaid, aligned at {at} "
                                     f"(shifted {shift:+.3f} s)", 8000)
        return shift

    def _overlay_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Overlay a recording", "",
                                              "MCAP recordings (*.mcap);;All files (*)")
        if path:
            self.overlay_file(path)

    def overlay_file(self, path: str) -> None:
        try:
            other = open_recording(path)
        except (OSError, NotARecording) as exc:
            self.statusBar().showMessage(f"{path}: {exc}", 8000)
            return
        names = self.common_marks(other)
        if not names:
            self.statusBar().showMessage(f"{Path(path).name}: no command or event in common "
                                         "to align at", 8000)
            return
        default = names.index(ALIGN_DEFAULT) if ALIGN_DEFAULT in names else 0
        at, ok = QInputDialog.getItem(self, "Align at", "align both recordings at the first",
                                      names, default, False)
        if ok:
            self.overlay(other, at)

    # ----- drops: another recording is overlaid -----
    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        if recording_urls(event.mimeData()):
            event.acceptProposedAction()

    def dropEvent(self, event: QDropEvent) -> None:
        urls = recording_urls(event.mimeData())
        if urls:
            event.acceptProposedAction()
            self.overlay_file(urls[0])

    def closeEvent(self, event: Any) -> None:
        self.plots.shutdown()
        super().closeEvent(event)
