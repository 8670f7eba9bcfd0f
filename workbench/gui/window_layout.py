"""The window's sizes: the default layout's dock sizes, the size on opening (most of a big
screen, never more than the screen), the command bar's shape where it is docked, and the
reset to the default layout. A mixin of ``MainWindow``, which provides the docks."""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDockWidget

from .window_sessions import LAYOUT_VERSION

# The default layout in pixels, sized for the smallest screen it must fit (1366x768): the
# work area takes what a bigger window adds.
LEFT_COLUMN_PX = 380
LOG_HEIGHT_PX = 190
ROBOT_WIDTH_PX = 430
DEFAULT_SIZE = (1600, 1000)
BIG_SCREEN_SHARE = 0.9  # of a screen bigger than the default size


class WindowLayout:
    """Layout handling of ``MainWindow`` (a ``QMainWindow`` with ``docks`` and panels)."""

    docks: dict[str, QDockWidget]
    commands: Any
    work_area: Any
    _default_layout: Any

    def _size_default_layout(self) -> None:
        docks = self.docks
        self.resizeDocks([docks["tree"]], [LEFT_COLUMN_PX], Qt.Orientation.Horizontal)
        self.resizeDocks([docks["tree"], docks["watch"]], [330, 290], Qt.Orientation.Vertical)
        self.resizeDocks([docks["log"]], [LOG_HEIGHT_PX], Qt.Orientation.Vertical)
        self.resizeDocks([docks["robot"]], [ROBOT_WIDTH_PX], Qt.Orientation.Horizontal)

    def _command_bar_moved(self, area: Qt.DockWidgetArea) -> None:
        strip = area in (Qt.DockWidgetArea.TopDockWidgetArea,
                         Qt.DockWidgetArea.BottomDockWidgetArea)
        self.commands.set_strip(strip)
        # A strip's title stands at its side: a title row would cost the plots height.
        dock = self.docks["commands"]
        vertical = QDockWidget.DockWidgetFeature.DockWidgetVerticalTitleBar
        dock.setFeatures(dock.features() | vertical if strip else dock.features() & ~vertical)

    def size_to_screen(self) -> None:
        """A first open (no saved size): the default size, or more on a big screen (most
        of it, for the plots), never more than the screen's free area."""
        screen = self.screen()
        if screen is not None:
            free = screen.availableGeometry()
            width = max(DEFAULT_SIZE[0], int(free.width() * BIG_SCREEN_SHARE))
            height = max(DEFAULT_SIZE[1], int(free.height() * BIG_SCREEN_SHARE))
            self.resize(width, height)
            self.move(free.left() + max(0, (free.width() - width) // 2),
                      free.top() + max(0, (free.height() - height) // 2))
        self.fit_to_screen()

    def fit_to_screen(self) -> None:
        """Never larger than the screen's free area (status bar included)."""
        screen = self.screen()
        if screen is None:
            return
        free = screen.availableGeometry()
        frame = self.frameGeometry().size() - self.size()  # the window manager's border
        width = min(self.width(), free.width() - frame.width())
        height = min(self.height(), free.height() - frame.height())
        if (width, height) != (self.width(), self.height()):
            self.resize(width, height)
            self.move(max(free.left(), min(self.x(), free.right() - width)),
                      max(free.top(), min(self.y(), free.bottom() - height)))

    def reset_layout(self) -> None:
        for dock in self.docks.values():
            dock.setVisible(True)
        self.restoreState(self._default_layout, LAYOUT_VERSION)
        self.work_area.setCurrentIndex(0)
