"""The command bar: the commands the connected target supports, as buttons and controls.

Buttons come from ``workbench.model.commands.COMMANDS`` filtered by the target's capabilities,
grouped in boxes; each runs on the link worker and reports in the status bar. With the motion
capability the bar adds the controls that take values: walking (a direction pad and sliders
for vx, vy, vyaw), the special actions listed by the firmware itself, head paths; with a
simulated body, a push (direction, strength, how long it lasts and builds up). The
status-rate box sets how often the firmware sends its STATUS record. A memory-only target
(gdb://) gets a note instead.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFrame,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QScrollArea,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from workbench.model import commands as cmd
from workbench.model.commands import DEFAULT_PUSH_NS, CommandSpec, PushSpec, WalkLimits, available
from workbench.model.records import Capability, HeadPath

from .link_bridge import LinkBridge

COLUMNS = 3  # group boxes per row
# Robot and motion first: they are what a user of the simulated robot reaches for.
GROUP_ORDER = ("Robot", "Motion", "Walk", "Special action", "Head", "Simulated body",
               "Firmware", "Parameters")
MEMORY_ONLY_NOTE = ("Memory access only (GDB server): the variable tree, watch list and polled "
                    "plots work; parameters, the firmware log, status and streaming need the "
                    "firmware's own protocol link.")
# (label, forward, left, turn) of the direction pad, row by row; None is the stop button.
PAD = ((("⟲", 0, 0, 1), ("↑", 1, 0, 0), ("⟳", 0, 0, -1)),
       (("←", 0, 1, 0), None, ("→", 0, -1, 0)),
       ((None, 0, 0, 0), ("↓", -1, 0, 0), (None, 0, 0, 0)))


def _grid_buttons(layout: QGridLayout, start: int, buttons: list[QWidget]) -> None:
    for offset, button in enumerate(buttons):
        layout.addWidget(button, (start + offset) // 2, (start + offset) % 2)


class CommandPanel(QWidget):
    message = Signal(str)

    def __init__(self, bridge: LinkBridge, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.limits = WalkLimits()
        self.buttons: dict[str, QPushButton] = {}
        self.special_names: list[str] = []
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QFrame.Shape.NoFrame)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.addWidget(scroll)
        self.inner = QWidget()
        scroll.setWidget(self.inner)
        self._grid = QGridLayout(self.inner)
        self._grid.setContentsMargins(2, 2, 2, 2)
        self._grid.setSpacing(4)
        self.placeholder = QLabel("Connect to a target to see its commands.")
        self._grid.addWidget(self.placeholder, 0, 0)
        self._boxes: list[QWidget] = []
        self.period_box = QSpinBox()
        self.period_box.setRange(0, 60000)
        self.period_box.setSingleStep(100)
        self.period_box.setValue(500)
        self.period_box.setSuffix(" ms")
        self.period_box.setToolTip("STATUS period (0 stops it)")
        self.period_box.editingFinished.connect(self._set_period)
        self.sliders: dict[str, QSlider] = {}
        self.special_box = QComboBox()
        self.head_box = QComboBox()
        self.pan_box = QDoubleSpinBox()
        self.tilt_box = QDoubleSpinBox()
        self.push_direction = QSpinBox()
        self.push_strength = QDoubleSpinBox()

    # ----- building -----
    def set_capabilities(self, capabilities: Capability | int | None) -> None:
        # The period box outlives the boxes: take it out before they are deleted.
        self.period_box.setParent(None)
        for box in self._boxes:
            self._grid.removeWidget(box)
            box.setParent(None)  # detach now: a later layout must not meet the old boxes
            box.deleteLater()
        self._boxes.clear()
        self.buttons.clear()
        self.sliders.clear()
        self.special_names = []
        self.placeholder.setVisible(capabilities is None)
        if capabilities is None:
            return
        caps = Capability(capabilities)
        specs = available(caps)
        wanted = {spec.group for spec in specs}
        motion = bool(caps & Capability.MOTION)
        groups: dict[str, QGridLayout] = {}
        for title in GROUP_ORDER:
            if title in wanted:
                groups[title] = self._group(title)
            elif motion and title == "Walk":
                self._walk_box()
            elif motion and title == "Special action":
                self._special_box()
            elif motion and title == "Head":
                self._head_box()
        counts = dict.fromkeys(groups, 0)
        for spec in specs:
            button = QPushButton(spec.label)
            button.setToolTip(spec.tooltip)
            if spec.danger:
                button.setStyleSheet("QPushButton { background: #c62828; color: white; "
                                     "font-weight: bold; }")
            button.clicked.connect(lambda _=False, s=spec: self.run(s))
            _grid_buttons(groups[spec.group], counts[spec.group], [button])
            counts[spec.group] += 1
            self.buttons[spec.label] = button
        if caps & Capability.STATUS and "Firmware" in groups:
            row = QHBoxLayout()
            row.addWidget(QLabel("Status every"))
            row.addWidget(self.period_box)
            groups["Firmware"].addLayout(row, (1 + counts["Firmware"]) // 2, 0, 1, 2)
        if motion:
            self._fetch_special_actions()
        if "Simulated body" in groups:
            self._push_controls(groups["Simulated body"], (1 + counts["Simulated body"]) // 2)
        if not caps & (Capability.LOG | Capability.PARAMETERS | Capability.STATUS):
            self._note(MEMORY_ONLY_NOTE)
        elif not motion:
            self._note("This firmware offers no motion or robot commands.")
        self._grid.setRowStretch(self._grid.rowCount(), 1)
        self._grid.setColumnStretch(COLUMNS, 1)

    def _place(self, widget: QWidget) -> None:
        index = len(self._boxes)
        self._grid.addWidget(widget, index // COLUMNS, index % COLUMNS,
                             Qt.AlignmentFlag.AlignTop)
        self._boxes.append(widget)

    def _group(self, title: str) -> QGridLayout:
        box = QGroupBox(title)
        layout = QGridLayout(box)
        layout.setContentsMargins(4, 2, 4, 4)
        layout.setSpacing(3)
        self._place(box)
        return layout

    def _note(self, text: str) -> None:
        note = QLabel(text)
        note.setWordWrap(True)
        note.setMinimumWidth(220)
        note.setStyleSheet("color: #666")
        self._place(note)

    def _walk_box(self) -> None:
        layout = self._group("Walk")
        pad = QGridLayout()
        pad.setSpacing(2)
        for r, row in enumerate(PAD):
            for c, entry in enumerate(row):
                if entry is None:
                    button = QPushButton("■")
                    button.setToolTip("stop walking")
                    button.clicked.connect(self.stop_walking)
                    self.buttons["pad stop"] = button
                elif entry[0] is None:
                    continue
                else:
                    label, forward, left, turn = entry
                    button = QPushButton(label)
                    button.setToolTip(f"walk: forward {forward}, left {left}, turn {turn}")
                    button.clicked.connect(lambda _=False, e=entry: self.pad(*e[1:]))
                    self.buttons[f"pad {label}"] = button
                button.setFixedSize(30, 26)
                pad.addWidget(button, r, c)
        layout.addLayout(pad, 0, 0, 3, 1)
        for row, (name, limit, unit, scale) in enumerate((
                ("vx", self.limits.vx, "m/s", 1000), ("vy", self.limits.vy, "m/s", 1000),
                ("vyaw", self.limits.vyaw, "rad/s", 1000))):
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(-round(limit * scale), round(limit * scale))
            slider.setMinimumWidth(90)
            value = QLabel()
            value.setMinimumWidth(70)
            slider.valueChanged.connect(
                lambda v, lab=value, u=unit: lab.setText(f"{v / 1000:+.2f} {u}"))
            slider.sliderReleased.connect(self.walk_from_sliders)
            slider.setValue(0)
            value.setText(f"+0.00 {unit}")
            layout.addWidget(QLabel(name), row, 1)
            layout.addWidget(slider, row, 2)
            layout.addWidget(value, row, 3)
            self.sliders[name] = slider
        go = QPushButton("Walk")
        go.setToolTip("walk at the sliders' velocity")
        go.clicked.connect(self.walk_from_sliders)
        layout.addWidget(go, 3, 1, 1, 3)
        self.buttons["Walk"] = go

    def _special_box(self) -> None:
        layout = self._group("Special action")
        self.special_box = QComboBox()
        self.special_box.setMinimumWidth(120)
        self.special_box.addItem("(asking the firmware…)")
        self.special_box.setEnabled(False)
        play = QPushButton("Play")
        play.setToolTip("play the chosen built-in action")
        play.clicked.connect(self.play_special)
        self.buttons["Play"] = play
        layout.addWidget(self.special_box, 0, 0)
        layout.addWidget(play, 1, 0)

    def _head_box(self) -> None:
        layout = self._group("Head")
        self.head_box = QComboBox()
        for path in HeadPath:
            self.head_box.addItem(path.name.lower().replace("_", " "), path)
        self.pan_box = QDoubleSpinBox()
        self.pan_box.setRange(-120.0, 120.0)
        self.pan_box.setSuffix("°")
        self.tilt_box = QDoubleSpinBox()
        self.tilt_box.setRange(-40.0, 60.0)
        self.tilt_box.setSuffix("°")
        go = QPushButton("Head path")
        go.setToolTip("start the head path (look-at uses pan and tilt)")
        go.clicked.connect(self.start_head_path)
        self.buttons["Head path"] = go
        layout.addWidget(self.head_box, 0, 0, 1, 2)
        layout.addWidget(QLabel("pan"), 1, 0)
        layout.addWidget(self.pan_box, 1, 1)
        layout.addWidget(QLabel("tilt"), 2, 0)
        layout.addWidget(self.tilt_box, 2, 1)
        layout.addWidget(go, 3, 0, 1, 2)

    def _push_controls(self, layout: QGridLayout, row: int) -> None:
        self.push_direction = QSpinBox()
        self.push_direction.setRange(0, 359)
        self.push_direction.setWrapping(True)
        self.push_direction.setSuffix("°")
        self.push_direction.setToolTip("0° pushes from behind (towards the front), 90° towards "
                                       "the robot's left")
        self.push_strength = QDoubleSpinBox()
        self.push_strength.setRange(0.0, 50.0)
        self.push_strength.setSingleStep(0.5)
        self.push_strength.setValue(DEFAULT_PUSH_NS)
        self.push_strength.setSuffix(" N·s")
        self.push_strength.setToolTip("impulse, delivered over the push's duration")
        self.push_duration = QDoubleSpinBox()
        self.push_duration.setRange(0.02, 10.0)
        self.push_duration.setSingleStep(0.1)
        self.push_duration.setValue(0.1)
        self.push_duration.setSuffix(" s")
        self.push_duration.setToolTip("how long the push lasts: 0.1 s is a shove, seconds a "
                                      "hand leaning on the robot")
        self.push_rise = QDoubleSpinBox()
        self.push_rise.setRange(0.0, 10.0)
        self.push_rise.setSingleStep(0.5)
        self.push_rise.setSuffix(" s")
        self.push_rise.setToolTip("the force builds up linearly over this time, then holds "
                                  "(at most the duration)")
        push = QPushButton("Push")
        push.setToolTip("push the torso with this impulse in this direction")
        push.clicked.connect(self.push)
        self.buttons["Push"] = push
        form = QGridLayout()
        form.addWidget(QLabel("direction"), 0, 0)
        form.addWidget(self.push_direction, 0, 1)
        form.addWidget(QLabel("strength"), 1, 0)
        form.addWidget(self.push_strength, 1, 1)
        form.addWidget(QLabel("lasts"), 2, 0)
        form.addWidget(self.push_duration, 2, 1)
        form.addWidget(QLabel("builds up"), 3, 0)
        form.addWidget(self.push_rise, 3, 1)
        form.addWidget(push, 4, 0, 1, 2)
        layout.addLayout(form, row, 0, 1, 2)

    # ----- actions -----
    def _submit(self, label: str, action: cmd.Action, done: str) -> None:
        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.message.emit(f"{label}: {error}")
            else:
                self.message.emit(f"{done}: {result}" if isinstance(result, str) else done)

        action(self.connection, finished)

    def run(self, spec: CommandSpec) -> None:
        self._submit(spec.label, spec.action, spec.done)

    def walk(self, vx: float, vy: float, vyaw: float) -> None:
        vx, vy, vyaw = self.limits.clamp(vx, vy, vyaw)
        self._submit("walk", cmd.walk(vx, vy, vyaw), "walking")  # queued walks coalesce

    def walk_from_sliders(self) -> None:
        if not self.sliders:
            return
        self.walk(*(self.sliders[name].value() / 1000 for name in ("vx", "vy", "vyaw")))

    def pad(self, forward: int, left: int, turn: int) -> None:
        vx, vy, vyaw = self.limits.pad(forward, left, turn)
        for name, value in (("vx", vx), ("vy", vy), ("vyaw", vyaw)):
            if name in self.sliders:
                self.sliders[name].blockSignals(True)
                self.sliders[name].setValue(round(value * 1000))
                self.sliders[name].blockSignals(False)
                self.sliders[name].valueChanged.emit(self.sliders[name].value())
        self.walk(vx, vy, vyaw)

    def stop_walking(self) -> None:
        for slider in self.sliders.values():
            slider.setValue(0)
        # Coalesces with the walk requests still queued: a stop overtakes them.
        self._submit("stop", lambda c, done: c.stop_motion(done, key="walk"), "stopping")

    def play_special(self) -> None:
        name = self.special_box.currentText()
        if name not in self.special_names:
            self.message.emit("special action: the firmware's list is not there yet")
            return
        self._submit(name, cmd.play_special(name), f"playing {name}")

    def start_head_path(self) -> None:
        path = HeadPath(self.head_box.currentData())
        self._submit("head path", cmd.head_path(path, self.pan_box.value(),
                                                self.tilt_box.value()),
                     f"head path {path.name.lower()}")

    def push(self) -> None:
        try:
            spec = PushSpec(float(self.push_direction.value()), self.push_strength.value(),
                            self.push_duration.value(), self.push_rise.value())
        except ValueError as exc:
            self.message.emit(f"push: {exc}")
            return
        self._submit("push", spec.action(),
                     f"pushed {spec.strength_ns:.1f} N·s ({spec.force_n:.1f} N over "
                     f"{spec.duration_s:g} s) towards {spec.direction_deg:.0f}°")

    def _fetch_special_actions(self) -> None:
        box = self.special_box

        def listed(result: Any, error: BaseException | None) -> None:
            if box is not self.special_box:  # the bar was rebuilt meanwhile
                return
            box.clear()
            if error is not None:
                box.addItem("(not available)")
                self.message.emit(f"special actions not listed: {error}")
                return
            self.special_names = list(result)
            box.addItems(self.special_names)
            box.setEnabled(True)

        self.connection.special_actions(listed)

    def _set_period(self) -> None:
        period = self.period_box.value()

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.message.emit(f"status period not set: {error}")
            else:
                self.period_box.setValue(int(result))
                self.message.emit(f"status every {result} ms")

        self.connection.set_status_period(period, finished)

