"""The window on a ``gdb://`` target: a memory-backed GDB stub on a real socket.

The stub answers the GDB Remote Serial Protocol from a byte store (``m`` reads, ``M``
writes), as a probe reading a running core would (``halt=0``). The window must connect
through its link worker, read a variable into the watch list, write an edit and read it
back, and say plainly that parameters, logs and the robot view are not there, with no error
in the log.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from gdb_stub import MemoryStub
from gui_helpers import wait_connected
from PySide6.QtCore import Qt

from firmware_bridge.protocol import Capability, LogLevel
from workbench.gui.command_dock import MEMORY_ONLY_NOTE
from workbench.gui.watch_model import VALUE as WATCH_VALUE
from workbench.introspect.program import Program
from workbench.model.link_worker import LinkSettings

VARIABLE = "fw_cycle_period_us"


@pytest.fixture
def stub() -> Iterator[MemoryStub]:
    server = MemoryStub()
    yield server
    server.close()


def test_gdb_target_watch_reads_and_writes_and_panels_say_what_is_missing(
        qtbot, window, stub, posix_files) -> None:
    elf = posix_files[0]
    node = Program.load(elf).resolve(VARIABLE)
    for i, byte in enumerate((10000).to_bytes(4, "little")):
        stub.memory[node.address + i] = byte
    window.connect_to(LinkSettings(f"gdb://127.0.0.1:{stub.port}?halt=0", elf))
    wait_connected(qtbot, window)
    info = window.bridge.info
    assert info.memory_only and info.hello is None
    assert not info.capabilities & (Capability.PARAMETERS | Capability.LOG | Capability.STREAMING)
    assert "memory access only" in window.target_label.text()

    window.watch.path_box.setText(VARIABLE)
    window.watch.add_typed()
    watch = window.watch.model
    index = watch.index(0, WATCH_VALUE)
    qtbot.waitUntil(lambda: watch.data(index) == "10000", timeout=5000)
    watch.setData(index, "1234")
    qtbot.waitUntil(lambda: watch.data(index) == "1234", timeout=5000)
    written = bytes(stub.memory[node.address + i] for i in range(4))
    assert int.from_bytes(written, "little") == 1234

    tabs = window.work_area.tabBar()  # the Parameters tab, opened as a user would
    qtbot.mouseClick(tabs, Qt.MouseButton.LeftButton, pos=tabs.tabRect(1).center())
    assert window.params.note.isVisible() and "no parameter registry" in window.params.note.text()
    assert window.params.table.topLevelItemCount() == 0
    assert not any(button.isEnabled() for button in window.params.action_buttons)
    notes = [box.text() for box in window.commands.findChildren(type(window.target_label))]
    assert MEMORY_ONLY_NOTE in notes
    assert window.robot_view.note.isVisible() and window.robot_view.sampler is None
    errors = [e.text for e in window.log.entries() if e.level >= LogLevel.ERROR]
    assert errors == []
    assert not any(p.startswith((b"c", b"\x03")) for p in stub.received)  # halt=0


def test_gdb_url_without_an_elf_is_refused_in_the_window(qtbot, window, stub) -> None:
    window.connect_to(LinkSettings(f"gdb://127.0.0.1:{stub.port}"))
    qtbot.waitUntil(lambda: any("needs an ELF" in w for w in window.warnings), timeout=5000)
    assert window.bridge.info is None
