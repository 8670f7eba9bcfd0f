"""The workbench's main window: work area, docks, menus, status bar, sessions.

The plots are the work area: the central widget, with the parameters and the tuning panel
as tabs beside them, so whatever the window's size the plots get most of it. Around it, made
to fit a 1366x768 screen with nothing cut: the command bar as a fixed-height strip along the
top, the variable tree over the watch list on the left, the protocol log and the robot view of
the simulated body under the work area; the link's actions and the emergency stop share the
menu bar's row. Every dock can be moved, tabbed, closed and reopened from the View menu; the
layout is part of the session. The window
owns one ``Connection`` (bound to Qt by ``LinkBridge``); it reacts to its events (connected,
lost, reconnected) by rebinding the panels, so a link that comes back keeps the watch list,
the tree and the layout as they were. A memory-only target (gdb://) gets the tree, watch list
and plots; the panels that need the firmware's protocol say they are not available instead of
failing.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QCloseEvent, QKeySequence
from PySide6.QtWidgets import (
    QDockWidget,
    QFileDialog,
    QFrame,
    QHBoxLayout,
    QLabel,
    QMainWindow,
    QScrollArea,
    QTabWidget,
    QToolBar,
    QToolButton,
    QWidget,
)

from workbench.gui.plots.plot_panel import PlotPanel
from workbench.model import session_file
from workbench.model.connection import Connection
from workbench.model.link_worker import LinkInfo, LinkSettings, LinkState
from workbench.model.log_buffer import KIND_EVENT, LogBuffer
from workbench.model.records import Capability, LogLevel

from . import gc_guard
from .command_dock import CommandPanel
from .connect_dialog import ConnectDialog, RecentFiles
from .edit_menu import add_edit_menu
from .link_bridge import LinkBridge
from .log_dock import LogPanel
from .params_dock import ParamsPanel
from .recording import install_recording
from .robot_view import RobotViewPanel
from .row_menu import attach_row_menus
from .status_line import LinkStatusLine
from .tree_dock import VariablePanel
from .tuning.tuning_panel import TuningPanel
from .watch_dock import WatchPanel
from .window_help import add_help_menu
from .window_layout import DEFAULT_SIZE, WindowLayout
from .window_sessions import LAYOUT_VERSION, WindowSessions

STATS_INTERVAL_MS = 500
PAUSE_KEY = "Ctrl+P"
ESTOP_KEY = "Ctrl+Space"
MESSAGE_MS = 8000
FREEZE_AFTER_MS = 2000  # after a connect: its panels are built and the first drops made
def _scrolled(panel: QWidget) -> QScrollArea:
    """A panel whose minimum size must not decide the window's: on a small screen it gets
    scroll bars instead of pushing the window past the screen's edge."""
    area = QScrollArea()
    area.setWidgetResizable(True)
    area.setFrameShape(QFrame.Shape.NoFrame)
    area.setWidget(panel)
    return area


class MainWindow(WindowLayout, WindowSessions, QMainWindow):
    def __init__(self, *, retry_interval: float = 1.0, log_capacity: int = 20_000) -> None:
        super().__init__()
        self.setWindowTitle("Firmware Workbench")
        self.resize(*DEFAULT_SIZE)
        self.setDockNestingEnabled(True)
        self.recent = RecentFiles()
        self.log = LogBuffer(log_capacity)
        self.connection = Connection(self.log, retry_interval=retry_interval)
        self.bridge = LinkBridge(self.connection, self)
        self.link_settings: LinkSettings | None = None
        self.session_path: str | None = None
        self.warnings: list[str] = []
        self._hidden_for_target: set[str] = set()  # docks hidden because a target lacks them

        self.commands = CommandPanel(self.bridge)
        self.tree = VariablePanel(self.bridge)
        self.watch = WatchPanel(self.bridge)
        self.plots = PlotPanel(self.bridge)
        self.log_panel = LogPanel(self.log)
        self.params = ParamsPanel(self.bridge)
        self.tuning = TuningPanel(self.bridge)
        self.robot_view = RobotViewPanel()
        self.docks: dict[str, QDockWidget] = {}
        self._build_docks()
        self._build_actions()
        self._build_status_bar()
        attach_row_menus(self)
        self.edit_menu = add_edit_menu(self)
        self.recording = install_recording(self)
        self._default_layout = self.saveState(LAYOUT_VERSION)

        self.bridge.stateChanged.connect(self._state_changed)
        self.bridge.connected.connect(self._connected)
        for panel in (self.commands, self.tree, self.watch, self.log_panel, self.params,
                      self.plots, self.robot_view, self.tuning):
            panel.message.connect(self.show_message)
        self.log_panel.levelChosen.connect(self.set_firmware_level)
        self.stats_timer = QTimer(self)
        self.stats_timer.setInterval(STATS_INTERVAL_MS)
        self.stats_timer.timeout.connect(self._update_stats)
        self.stats_timer.start()

    # ----- construction -----
    def _dock(self, name: str, title: str, widget: QWidget) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock-{name}")
        dock.setWidget(widget)
        dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                         | QDockWidget.DockWidgetFeature.DockWidgetClosable
                         | QDockWidget.DockWidgetFeature.DockWidgetFloatable)
        self.docks[name] = dock
        return dock

    def _build_docks(self) -> None:
        left = Qt.DockWidgetArea.LeftDockWidgetArea
        right = Qt.DockWidgetArea.RightDockWidgetArea
        top = Qt.DockWidgetArea.TopDockWidgetArea
        bottom = Qt.DockWidgetArea.BottomDockWidgetArea
        vertical = Qt.Orientation.Vertical
        horizontal = Qt.Orientation.Horizontal
        # The plots are the work area: the central widget, which takes whatever the docks
        # leave, so a window of any size gives the plots the most room. The parameters and the
        # tuning panel are tabs beside them: both need room as the plots do.
        self.work_area = QTabWidget()
        self.work_area.setObjectName("work-area")
        self.work_area.setDocumentMode(True)
        for title, panel in (("Plots", self.plots), ("Parameters", self.params),
                             ("Tuning", self.tuning)):
            self.work_area.addTab(_scrolled(panel), title)
        self.setCentralWidget(self.work_area)
        commands = self._dock("commands", "Command bar", self.commands)
        tree = self._dock("tree", "Variables", self.tree)
        watch = self._dock("watch", "Watch list", self.watch)
        log = self._dock("log", "Protocol log", self.log_panel)
        robot = self._dock("robot", "Robot view", self.robot_view)
        # The tree and the watch list run the window's whole height; the log and the robot
        # view sit under the work area only; the command bar is a strip across the top.
        self.setCorner(Qt.Corner.BottomLeftCorner, left)
        self.setCorner(Qt.Corner.BottomRightCorner, right)
        self.addDockWidget(top, commands)
        commands.dockLocationChanged.connect(self._command_bar_moved)
        self._command_bar_moved(top)
        self.addDockWidget(left, tree)
        self.splitDockWidget(tree, watch, vertical)
        self.addDockWidget(bottom, log)
        self.splitDockWidget(log, robot, horizontal)
        self._size_default_layout()

        self.warning_bar = QToolBar("Warnings", self)
        self.warning_bar.setObjectName("toolbar-warnings")
        self.warning_label = QLabel()
        self.warning_label.setWordWrap(True)
        self.warning_label.setStyleSheet(
            "background: #fff3cd; color: #664d03; padding: 4px; border: 1px solid #e0c36c;")
        self.warning_bar.addWidget(self.warning_label)
        self.addToolBarBreak()
        self.addToolBar(Qt.ToolBarArea.TopToolBarArea, self.warning_bar)
        self.warning_bar.setVisible(False)

    def _build_actions(self) -> None:
        file_menu = self.menuBar().addMenu("&File")
        self.connect_action = QAction("&Connect…", self, shortcut=QKeySequence("Ctrl+K"))
        self.connect_action.triggered.connect(self.connect_dialog)
        self.sim_action = QAction("Simulated robot", self, shortcut=QKeySequence("Ctrl+Shift+K"))
        self.sim_action.triggered.connect(lambda: self.connect_to(LinkSettings("sim://")))
        self.disconnect_action = QAction("&Disconnect", self)
        self.disconnect_action.triggered.connect(self.disconnect)
        open_elf = QAction("Open &ELF…", self)
        open_elf.triggered.connect(self._open_elf_dialog)
        self.recent_menu = file_menu.addMenu("Recent ELF files")
        self.recent_menu.aboutToShow.connect(self._fill_recent)
        self.recent_sessions_menu = file_menu.addMenu("Recent sessions")
        self.recent_sessions_menu.aboutToShow.connect(self._fill_recent_sessions)
        self.fresh_action = QAction("Start a &fresh session", self)
        self.fresh_action.setToolTip("forget the watch list, the plots and the layout (the "
                                     "window restores the last session when it opens)")
        self.fresh_action.triggered.connect(self.fresh_session)
        open_session = QAction("&Open session…", self, shortcut=QKeySequence.StandardKey.Open)
        open_session.triggered.connect(self._open_session_dialog)
        save_session = QAction("&Save session…", self, shortcut=QKeySequence.StandardKey.Save)
        save_session.triggered.connect(self._save_session_dialog)
        quit_action = QAction("&Quit", self, shortcut=QKeySequence.StandardKey.Quit)
        quit_action.triggered.connect(self.close)
        for action in (self.connect_action, self.sim_action, self.disconnect_action, open_elf):
            file_menu.addAction(action)
        file_menu.addMenu(self.recent_menu)
        file_menu.addSeparator()
        file_menu.addAction(open_session)
        file_menu.addMenu(self.recent_sessions_menu)
        file_menu.addAction(save_session)
        file_menu.addAction(self.fresh_action)
        file_menu.addSeparator()
        file_menu.addAction(quit_action)

        view_menu = self.menuBar().addMenu("&View")
        for index in range(self.work_area.count()):
            show_tab = QAction(self.work_area.tabText(index), self,
                               shortcut=QKeySequence(f"Alt+{index + 1}"))
            show_tab.triggered.connect(lambda _=False, i=index: self.work_area.setCurrentIndex(i))
            view_menu.addAction(show_tab)
        view_menu.addSeparator()
        for dock in self.docks.values():
            view_menu.addAction(dock.toggleViewAction())
        view_menu.addSeparator()
        reset = QAction("Reset layout", self)
        reset.triggered.connect(self.reset_layout)
        view_menu.addAction(reset)

        link_buttons = []
        for action in (self.connect_action, self.sim_action, self.disconnect_action, open_elf):
            button = QToolButton()
            button.setDefaultAction(action)
            button.setAutoRaise(True)
            link_buttons.append(button)
        self.target_label = QLabel("  not connected")
        self.pause_action = QAction("Pause plots", self, shortcut=QKeySequence(PAUSE_KEY),
                                    checkable=True)
        self.pause_action.setShortcutContext(Qt.ShortcutContext.ApplicationShortcut)
        self.pause_action.toggled.connect(self.plots.set_paused)
        self.plots.pause_action.toggled.connect(self.pause_action.setChecked)
        self.estop_action = QAction("EMERGENCY STOP", self, shortcut=QKeySequence(ESTOP_KEY))
        self.estop_action.setShortcutContext(Qt.ShortcutContext.ApplicationShortcut)
        self.estop_action.setToolTip(f"torque off at once ({ESTOP_KEY}); Torque on in the "
                                     "command bar ends it")
        self.estop_action.triggered.connect(self.emergency_stop)
        self.addAction(self.pause_action)
        self.addAction(self.estop_action)
        # In the menu bar's corner: a toolbar can be hidden or overflow, the menu bar cannot.
        self.estop_button = QToolButton()
        self.estop_button.setDefaultAction(self.estop_action)
        self.estop_button.setObjectName("emergency-stop")
        self.estop_button.setStyleSheet(
            "QToolButton#emergency-stop { background: #c62828; color: white; font-weight: bold;"
            " padding: 4px 14px; border: 2px solid #7f0000; border-radius: 4px; }")
        # The link's actions share the menu bar's row with the emergency stop: on a 768-pixel
        # screen a toolbar row of its own is height the plots need.
        corner = self.menu_corner = QWidget()  # held: the menu bar does not own it
        row = self._link_row = QHBoxLayout(corner)
        row.setContentsMargins(0, 0, 4, 0)
        row.setSpacing(6)
        for button in link_buttons:
            row.addWidget(button)
        row.addWidget(self.target_label)
        row.addSpacing(12)
        row.addWidget(self.estop_button)
        self.menuBar().setCornerWidget(corner, Qt.Corner.TopRightCorner)
        view_menu.addAction(self.pause_action)

        self.help_actions = add_help_menu(self)

    def emergency_stop(self) -> None:
        """Torque off now, whatever has the focus; says so if the target cannot."""
        info = self.bridge.info
        if info is None or not info.capabilities & Capability.MOTION:
            self.show_message("emergency stop: no robot with motion on this link")
            return

        def finished(_result: Any, error: BaseException | None) -> None:
            self.show_message(f"emergency stop failed: {error}" if error is not None
                              else "EMERGENCY STOP: torque off (Torque on ends it)")

        self.connection.emergency_stop(finished)

    def _build_status_bar(self) -> None:
        self.status_line = LinkStatusLine()
        for widget in self.status_line.widgets():
            self.statusBar().addPermanentWidget(widget)

    # ----- connection -----
    def connect_to(self, settings: LinkSettings) -> None:
        self.link_settings = settings
        self.recent.add("url", settings.url)
        self.recent.add("elf", settings.elf)
        self.recent.add("map", settings.map_path)
        self._set_target_text(f"  {settings.url}")
        self.connection.connect(settings)

    def disconnect(self) -> None:
        self.connection.disconnect()

    def connect_dialog(self) -> None:
        dialog = ConnectDialog(self.recent, self.link_settings, self)
        if dialog.exec():
            try:
                self.connect_to(dialog.settings())
            except ValueError as exc:
                self.show_message(str(exc))

    def _open_elf_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open the firmware's ELF", "",
                                              "ELF files (*.elf *.so);;All files (*)")
        if path:
            self.use_elf(path)

    def use_elf(self, path: str, map_path: str | None = None) -> None:
        """Reconnect to the current target with another ELF (and map)."""
        current = self.link_settings or LinkSettings("sim://")
        self.connect_to(LinkSettings(current.url, path, map_path, current.baudrate,
                                     current.timeout))

    def _fill_recent(self) -> None:
        self._fill_menu(self.recent_menu, "elf", self.use_elf)

    def _fill_recent_sessions(self) -> None:
        self._fill_menu(self.recent_sessions_menu, "session", self.open_session)

    def _fill_menu(self, menu: Any, kind: str, open_one: Any) -> None:
        menu.clear()
        paths = [p for p in self.recent.get(kind) if Path(p).is_file()]
        for path in paths:
            action = menu.addAction(path)
            action.triggered.connect(lambda _=False, p=path: open_one(p))
        if not paths:
            menu.addAction("(none yet)").setEnabled(False)

    def _state_changed(self, state: LinkState, message: str) -> None:
        self.status_line.set_state(state, message)
        kept = self.connection.settings
        if state is LinkState.CONNECTED and self.bridge.info is not None and kept is not None \
                and self.link_settings is not None and kept.url != self.link_settings.url:
            # A connect elsewhere failed and the running link was kept: say so, show it.
            self.link_settings = kept
            self._show_target(self.bridge.info)
            self.show_message(message)
            self._set_warnings([message])
            return
        if state is not LinkState.CONNECTED:
            self.robot_view.set_robot(None)
        if state is LinkState.DISCONNECTED:
            self.commands.set_capabilities(None)
            self._set_target_text("  not connected")
            if message and message not in ("disconnected", "stopped"):
                self.show_message(message)
                self._set_warnings([message])
        elif state is LinkState.RECONNECTING:
            self.show_message(f"link lost, reconnecting: {message}")

    def _connected(self, info: LinkInfo) -> None:
        # Warnings first: showing their bar re-lays out the window, cheaper before the tree
        # holds a big ELF's rows.
        self._set_warnings(info.warnings)
        self.recent.add("elf", info.elf_path)  # also the ELF a target named itself (sim://)
        self.tree.set_program(info.program)
        self.tree.set_session(info.session)
        self.watch.set_session(info.session)
        self.commands.set_capabilities(info.capabilities)
        self.robot_view.set_robot(info.robot)
        self._show_robot_docks(info)
        if info.capabilities & Capability.PARAMETERS:
            self.params.refresh()
            self.tuning.refresh()
        else:
            self.params.set_unavailable("This target has no parameter registry on its link "
                                        "(memory access only).")
        self.set_firmware_level(self.log_panel.level)
        self._show_target(info)
        self.show_message(f"connected to {info.url}")
        # The program and the panels built for it live as long as the connection: frozen
        # out of the periodic full collections, once they are built (gc_guard).
        QTimer.singleShot(FREEZE_AFTER_MS, self, gc_guard.freeze)

    def _show_robot_docks(self, info: LinkInfo) -> None:
        """A firmware that says it is no humanoid (it has a handshake, but neither motion
        commands nor a body: one that embeds only the agent) gets no robot view and no command
        bar; a humanoid without a body, or a memory-only link, keeps them with their notes;
        a robot brings them back."""
        humanoid = bool(info.capabilities & Capability.MOTION) or info.robot is not None
        shown = humanoid or info.memory_only
        for name in ("robot", "commands"):
            dock = self.docks[name]
            if not shown and dock.isVisible():
                dock.hide()
                self._hidden_for_target.add(name)
            elif shown and name in self._hidden_for_target:
                dock.show()  # only what was hidden for a target: a dock the user closed stays
                self._hidden_for_target.discard(name)

    def _show_target(self, info: LinkInfo) -> None:
        hello = info.hello
        name = (f"{hello.firmware_name} {hello.firmware_version}" if hello is not None
                else "GDB server, memory access only")
        elf = Path(info.elf_path).name if info.elf_path else "–"
        self._set_target_text(f"  {info.url} — {name}  ELF {elf}")
        self.target_label.setToolTip(f"{info.url} — {name}\nELF {info.elf_path or '–'}")

    def add_link_action(self, action: QAction) -> QToolButton:
        """A button for ``action`` in the menu bar's row, after the link's own (Record)."""
        button = QToolButton()
        button.setDefaultAction(action)
        button.setAutoRaise(True)
        self._link_row.insertWidget(self._link_row.indexOf(self.target_label), button)
        self.menuBar().setCornerWidget(self.menu_corner, Qt.Corner.TopRightCorner)
        return button

    def _set_target_text(self, text: str) -> None:
        self.target_label.setText(text)
        # The menu bar sizes its corner only when the corner is set: set it again, so the
        # longer text gets its room.
        self.menuBar().setCornerWidget(self.menu_corner, Qt.Corner.TopRightCorner)

    def _set_warnings(self, warnings: list[str]) -> None:
        self.warnings = list(warnings)
        self.warning_label.setText("⚠ " + "\n⚠ ".join(warnings) if warnings else "")
        self.warning_bar.setVisible(bool(warnings))

    def set_firmware_level(self, level: LogLevel) -> None:
        if self.bridge.info is None:  # not connected: the level is sent on connecting
            return
        if not self.bridge.info.capabilities & Capability.LOG:
            return  # no firmware log on this link (gdb://): the panel filters locally only

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.show_message(f"firmware log level not set: {error}")
            else:
                self.log.append(KIND_EVENT, LogLevel.INFO,
                                f"firmware log level set to {level.name.lower()}")

        self.connection.set_log_level(level, finished, key="log-level")

    def _update_stats(self) -> None:
        stats, status = self.connection.stats()
        self.status_line.update_from(stats, status)

    def show_message(self, text: str) -> None:
        self.statusBar().showMessage(text, MESSAGE_MS)

    # ----- layout and sessions -----
    def closeEvent(self, event: QCloseEvent) -> None:
        last = session_file.last_session_path()
        try:
            last.parent.mkdir(parents=True, exist_ok=True)
            session_file.save(self.session_state(), last)
        except OSError as exc:  # closing must not stop on this; say it where it is seen
            print(f"workbench: last session not saved to {last}: {exc}", file=sys.stderr)
        self.shutdown()
        super().closeEvent(event)

    def shutdown(self) -> None:
        self.recording.shutdown()
        self.stats_timer.stop()
        self.robot_view.shutdown()
        self.tuning.shutdown()
        self.plots.shutdown()
        self.watch.timer.stop()
        self.tree.live_timer.stop()
        self.log_panel.timer.stop()
        self.connection.stop()
