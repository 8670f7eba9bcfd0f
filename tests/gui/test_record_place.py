"""Where the Record button records: a folder the user chooses (the default shown, kept in the
settings for the next session) and a file name from the date, the time and the firmware.

The dialog is driven as a user does (typing, the OK button); the recording is a real one of
``sim://``, started and stopped with the Record action.
"""

from __future__ import annotations

import time
from pathlib import Path

from gui_helpers import wait_connected
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialogButtonBox

from workbench.gui.recording.record_settings import (
    DEFAULT_PATTERN,
    RecordPlace,
    file_name,
    free_path,
)
from workbench.model.link_worker import LinkSettings


def test_the_folder_and_name_are_chosen_kept_and_used(qtbot, window, sim_url, tmp_path: Path,
                                                      monkeypatch) -> None:
    default = tmp_path / "default-recordings"
    monkeypatch.setenv("WORKBENCH_RECORDINGS", str(default))
    control = window.recording
    control.place.set(None, DEFAULT_PATTERN)  # as a first session finds it
    control.directory = None  # (the setter: back to the default, shown in the tip)
    assert control.directory == default and not control.place.chosen
    assert str(default) in control.action.statusTip()

    dialog = control.place_dialog()
    qtbot.waitUntil(dialog.isVisible)
    assert dialog.folder.text() == "" and dialog.folder.placeholderText() == str(default)
    assert str(default) in dialog.default_label.text()
    chosen = tmp_path / "chosen"
    dialog.folder.setText(str(chosen))
    dialog.pattern.setText("{oops}-{date}")
    ok = dialog.buttons.button(QDialogButtonBox.StandardButton.Ok)
    assert not ok.isEnabled() and "{oops}" in dialog.preview.text()
    dialog.pattern.setText("run-{firmware}-{date}-{time}")
    assert ok.isEnabled() and str(chosen) in dialog.preview.text()
    qtbot.mouseClick(ok, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not dialog.isVisible())
    assert control.directory == chosen and control.place.pattern == "run-{firmware}-{date}-{time}"
    assert str(chosen) in control.action.statusTip()
    kept = RecordPlace()  # what the next session reads from the settings
    assert kept.directory == chosen and kept.pattern == "run-{firmware}-{date}-{time}"

    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    firmware = window.connection.info.hello.firmware_name
    assert firmware
    control.action.trigger()
    assert control.recording
    control.action.trigger()
    qtbot.waitUntil(lambda: control._closing is None, timeout=20000)
    path = control.last_path
    assert path is not None and path.parent == chosen and path.is_file()
    assert path.name.startswith(f"run-{file_name('{firmware}', firmware)[:-5]}-"
                                f"{time.strftime('%Y%m%d')}-")
    assert path.suffix == ".mcap"

    # Back to the default with the dialog's Default button.
    dialog = control.place_dialog()
    qtbot.waitUntil(dialog.isVisible)
    default_button = next(b for b in dialog.findChildren(type(ok)) if b.text() == "Default")
    qtbot.mouseClick(default_button, Qt.MouseButton.LeftButton)
    assert dialog.folder.text() == ""
    qtbot.mouseClick(dialog.buttons.button(QDialogButtonBox.StandardButton.Ok),
                     Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not dialog.isVisible())
    assert control.directory == default and not RecordPlace().chosen


def test_names_from_the_pattern_never_overwrite(tmp_path: Path) -> None:
    when = time.mktime((2026, 12, 21, 23, 4, 5, 0, 0, -1))
    assert file_name("{firmware}-{date}-{time}", "humanoid fw/1", when) == \
        "humanoid_fw_1-20261221-230405.mcap"
    assert file_name("{date}", None, when) == "20261221.mcap"
    assert file_name("{firmware}.mcap", None, when) == "target.mcap"
    (tmp_path / "a.mcap").write_bytes(b"")
    (tmp_path / "a-2.mcap").write_bytes(b"")
    assert free_path(tmp_path, "a.mcap") == tmp_path / "a-3.mcap"
    assert free_path(tmp_path, "b.mcap") == tmp_path / "b.mcap"
