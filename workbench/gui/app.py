"""Starting the window: the Qt application, the first connection, screenshots for the docs.

``run(options)`` builds the ``QApplication`` and the ``MainWindow``, restores a session (or the
last one) or connects to the given URL, optionally expands tree rows and adds watch entries
(for demonstrations), and with ``screenshot`` saves a capture of the window (or of one dock)
after ``quit_after`` seconds and exits.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication

from workbench.model import session_file
from workbench.model.link_worker import LinkInfo, LinkSettings
from workbench.model.records import LogLevel

from .gc_guard import collect_in_gui_thread
from .main_window import MainWindow


@dataclass
class GuiOptions:
    url: str | None = None
    elf: str | None = None
    map_path: str | None = None
    baudrate: int | None = None
    session: str | None = None
    restore_last: bool = True  # the last session comes back unless asked not to
    screenshot: str | None = None
    screenshot_dock: str | None = None
    quit_after: float | None = None
    expand: list[str] = field(default_factory=list)
    watch: list[str] = field(default_factory=list)
    log_level: str | None = None
    live: bool = False


def start(window: MainWindow, options: GuiOptions) -> None:
    """Apply the options to a fresh window: session or URL, then demonstration extras."""
    if options.log_level:
        window.log_panel.set_level(LogLevel.parse(options.log_level))
    session = options.session
    if session is None and options.restore_last and session_file.last_session_path().is_file():
        session = str(session_file.last_session_path())
    opened = session is not None and window.open_session(session, connect=options.url is None)
    if opened and options.url is None:
        _extras(window, options)
        return
    url = options.url or "sim://"
    settings = LinkSettings(url, options.elf, options.map_path)
    if options.baudrate:
        settings = LinkSettings(url, options.elf, options.map_path, options.baudrate)
    window.connect_to(settings)
    _extras(window, options)


def _extras(window: MainWindow, options: GuiOptions) -> None:
    if options.live:
        window.tree.live_box.setChecked(True)
    if not options.expand and not options.watch:
        return

    def on_connected(info: LinkInfo) -> None:
        if options.watch:
            window.watch.model.add_paths(options.watch)
        for path in options.expand:
            index = window.tree.model.index_of_path(path)
            if index.isValid():
                window.tree.view.expand(index)
                window.tree.view.scrollTo(index, window.tree.view.ScrollHint.PositionAtTop)
                window.tree.read_items([window.tree.model.item(index)])
            else:
                window.show_message(f"--expand: no top-level variable {path!r}")

    window.bridge.connected.connect(on_connected)


def run(options: GuiOptions) -> int:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("Firmware Workbench")
    collect_in_gui_thread(app)  # worker threads must never run Qt destructors
    window = MainWindow()
    window.size_to_screen()  # a restored session's own size replaces it
    window.show()
    start(window, options)
    if options.quit_after is not None:
        def finish() -> None:
            if options.screenshot:
                widget = window.docks.get(options.screenshot_dock or "", window)
                if not widget.grab().save(options.screenshot):
                    print(f"workbench: cannot save screenshot {options.screenshot}",
                          file=sys.stderr)
            window.close()

        QTimer.singleShot(int(options.quit_after * 1000), finish)
    code = app.exec()
    window.shutdown()
    return int(code)


def run_recording(path: str, *, screenshot: str | None = None,
                  quit_after: float | None = None) -> int:
    """The window on a recording opened offline (``workbench gui run.mcap``): this module
    stays the one entry point the command line imports."""
    from .recording.offline_app import run_offline

    return run_offline(path, screenshot=screenshot, quit_after=quit_after)
