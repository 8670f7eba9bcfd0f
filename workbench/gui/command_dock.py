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

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import Qt, QTimer, Signal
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
    QSizePolicy,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from workbench.model import commands as cmd
from workbench.model.commands import DEFAULT_PUSH_NS, CommandSpec, PushSpec, WalkLimits, available
from workbench.model.records import Capability, HeadPath

from .link_bridge import LinkBridge

COLUMNS = 3  # group boxes per row in a side column; along the top they all share one row
# Built per turn of the event loop: the biggest group (Walk) costs 15-17 ms on a loaded machine
# (two a turn were 44 ms, and the whole bar came no sooner: each turn waits for the CPU anyway).
GROUPS_PER_TURN = 1
STRIP_ROWS = 3  # the tallest group's rows of controls when the bar is a strip
# Robot and motion first: they are what a user of the simulated robot reaches for.
GROUP_ORDER = ("Robot", "Motion", "Walk", "Special action", "Head", "Simulated body",
               "Firmware")
MEMORY_ONLY_NOTE = ("Memory access only (GDB server): the variable tree, watch list and polled "
                    "plots work; parameters, the firmware log, status and streaming need the "
                    "firmware's own protocol link.")
# (label, forward, left, turn) of the direction pad, row by row; None is the stop button.
GROUP_MARGINS = (3, 1, 3, 3)
GROUP_SPACING = 3
PAD_BUTTON = (28, 26)
PAD_SPACING = 2
# Narrower buttons than the style's default: the strip has a 1366-pixel screen to fit.
COMPACT_STYLE = "QPushButton { padding: 3px 8px; }"
# Commands the window offers elsewhere, so the strip stays narrow enough for a 1366-pixel
# screen: the emergency stop in the menu bar's corner (always visible), the parameters'
# storage and defaults on the Parameters tab.
OFFERED_ELSEWHERE = ("Emergency stop", "Save to storage", "Load from storage", "Defaults")
PAD = ((("⟲", 0, 0, 1), ("↑", 1, 0, 0), ("⟳", 0, 0, -1)),
       (("←", 0, 1, 0), None, ("→", 0, -1, 0)),
       ((None, 0, 0, 0), ("↓", -1, 0, 0), (None, 0, 0, 0)))


def _place_button(layout: QGridLayout, index: int, button: QWidget) -> None:
    """Buttons fill a group column by column, ``STRIP_ROWS`` to a column: the strip stays
    ``STRIP_ROWS`` rows high however many buttons a group has."""
    layout.addWidget(button, index % STRIP_ROWS, index // STRIP_ROWS)


class CommandPanel(QWidget):
    message = Signal(str)

    def __init__(self, bridge: LinkBridge, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.limits = WalkLimits()
        self.buttons: dict[str, QPushButton] = {}
        self.special_names: list[str] = []
        self.strip = True
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QFrame.Shape.NoFrame)
        self.scroll = scroll
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.addWidget(scroll)
        self.inner = QWidget()
        self.inner.setStyleSheet(COMPACT_STYLE)
        scroll.setWidget(self.inner)
        self._grid = QGridLayout(self.inner)
        self._grid.setContentsMargins(2, 2, 2, 2)
        self._grid.setSpacing(3)
        self.placeholder = QLabel("Connect to a target to see its commands.")
        self._grid.addWidget(self.placeholder, 0, 0)
        self._boxes: list[QWidget] = []
        self._steps: list[Callable[[], None]] = []  # the groups still to build, in order
        self._build_timer = QTimer(self)
        self._build_timer.setSingleShot(True)
        self._build_timer.setInterval(0)
        self._build_timer.timeout.connect(self._build_next)
        self.set_strip(True)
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
        """Build the bar for a target's ``capabilities`` (``None``: not connected). The
        first groups come at once, the others ``GROUPS_PER_TURN`` per turn of the event loop
        (``building`` says whether some are still to come): all of them at once cost the GUI
        thread a stall of the connect, 40-80 ms on a loaded machine."""
        self._steps.clear()
        self._build_timer.stop()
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
        specs = [spec for spec in available(caps) if spec.label not in OFFERED_ELSEWHERE]
        motion = bool(caps & Capability.MOTION)
        steps: list[Callable[[], None]] = []
        for title in GROUP_ORDER:
            members = [spec for spec in specs if spec.group == title]
            if members:
                steps.append(lambda t=title, m=members: self._spec_group(t, m, caps))
            elif motion and title == "Walk":
                steps.append(self._walk_box)
            elif motion and title == "Special action":
                steps.append(self._special_box)
            elif motion and title == "Head":
                steps.append(self._head_box)
        note = None
        if not caps & (Capability.LOG | Capability.PARAMETERS | Capability.STATUS):
            note = MEMORY_ONLY_NOTE
        elif not motion:
            note = "This firmware offers no motion or robot commands."
        if note is not None:
            steps.append(lambda: self._note(note))
        if motion:
            steps.append(self._fetch_special_actions)
        # The stretch beyond the last group from the start, so that the groups stand where
        # they end up while the later ones come, not spread over the bar's width.
        boxes = len(steps) - motion
        if boxes:
            row, column = self._cell(boxes - 1)
            self._grid.setRowStretch(max(self._grid.rowCount(), row + 1), 1)
            self._grid.setColumnStretch(max(self._grid.columnCount(), column + 1), 1)
        self._steps = steps
        self._build_next()

    def building(self) -> bool:
        """Some of the bar's groups are still to come (see ``set_capabilities``)."""
        return bool(self._steps)

    def _build_next(self) -> None:
        for _ in range(GROUPS_PER_TURN):
            if self._steps:
                self._steps.pop(0)()
        if self._steps:
            self._build_timer.start()

    def _spec_group(self, title: str, specs: list[CommandSpec], caps: Capability) -> None:
        layout = self._group(title)
        for index, spec in enumerate(specs):
            button = QPushButton(spec.label)
            button.setToolTip(spec.tooltip)
            if spec.danger:
                button.setStyleSheet("QPushButton { background: #c62828; color: white; "
                                     "font-weight: bold; }")
            button.clicked.connect(lambda _=False, s=spec: self.run(s))
            _place_button(layout, index, button)
            self.buttons[spec.label] = button
        if title == "Firmware" and caps & Capability.STATUS:
            row = QHBoxLayout()
            row.addWidget(QLabel("every"))
            row.addWidget(self.period_box)
            layout.addLayout(row, len(specs), 0)
        if title == "Simulated body":
            self._push_controls(layout)

    def _place(self, widget: QWidget) -> None:
        self._boxes.append(widget)
        self._grid.addWidget(widget, *self._cell(len(self._boxes) - 1), Qt.AlignmentFlag.AlignTop)

    def _cell(self, index: int) -> tuple[int, int]:
        return (0, index) if self.strip else (index // COLUMNS, index % COLUMNS)

    def set_strip(self, strip: bool) -> None:
        """One row of groups at a fixed height (the bar along the top or bottom), or a grid
        of ``COLUMNS`` (in a side column). The strip's height does not depend on what the
        target offers, so connecting never moves the docks beside it."""
        self.strip = strip
        for index, box in enumerate(self._boxes):
            self._grid.removeWidget(box)
            self._grid.addWidget(box, *self._cell(index), Qt.AlignmentFlag.AlignTop)
        policy = Qt.ScrollBarPolicy
        self.scroll.setVerticalScrollBarPolicy(policy.ScrollBarAlwaysOff if strip
                                               else policy.ScrollBarAsNeeded)
        if strip:
            self.setFixedHeight(self.strip_height())
        else:
            self.setMinimumHeight(0)
            self.setMaximumHeight(16777215)

    def strip_height(self) -> int:
        """The height of a group of ``STRIP_ROWS`` rows of the tallest controls the bar
        holds (measured on a sample, so fonts and style decide, not a guess), and the
        scroll bar a narrow window needs."""
        sample = QGroupBox("X")
        sample.setStyleSheet(COMPACT_STYLE)
        layout = QGridLayout(sample)
        layout.setContentsMargins(*GROUP_MARGINS)
        layout.setSpacing(GROUP_SPACING)
        pad = QGridLayout()  # the walk's direction pad: STRIP_ROWS rows of fixed buttons
        pad.setSpacing(PAD_SPACING)
        for row in range(STRIP_ROWS):
            for column, control in enumerate((QPushButton("X"), QSpinBox(), QComboBox(),
                                              QSlider(Qt.Orientation.Horizontal))):
                layout.addWidget(control, row, column)
            button = QPushButton("X")
            button.setFixedSize(*PAD_BUTTON)
            pad.addWidget(button, row, 0)
        layout.addLayout(pad, 0, 4, STRIP_ROWS, 1)
        margins = self._grid.contentsMargins()
        bar = self.scroll.horizontalScrollBar().sizeHint().height()
        return sample.sizeHint().height() + margins.top() + margins.bottom() + bar

    def _group(self, title: str) -> QGridLayout:
        box = QGroupBox(title)
        layout = QGridLayout(box)
        layout.setContentsMargins(*GROUP_MARGINS)
        layout.setSpacing(GROUP_SPACING)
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
        pad.setSpacing(PAD_SPACING)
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
                button.setFixedSize(*PAD_BUTTON)
                pad.addWidget(button, r, c)
        layout.addLayout(pad, 0, 0, 3, 1)
        for row, (name, limit, unit, scale) in enumerate((
                ("vx", self.limits.vx, "m/s", 1000), ("vy", self.limits.vy, "m/s", 1000),
                ("vyaw", self.limits.vyaw, "rad/s", 1000))):
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(-round(limit * scale), round(limit * scale))
            slider.setMinimumWidth(64)
            value = QLabel()
            value.setMinimumWidth(36)
            slider.valueChanged.connect(lambda v, lab=value: lab.setText(f"{v / 1000:+.2f}"))
            slider.sliderReleased.connect(self.walk_from_sliders)
            slider.setValue(0)
            value.setText("+0.00")
            label = QLabel(name)
            label.setToolTip(f"{name} in {unit}")
            slider.setToolTip(f"{name} in {unit}")
            layout.addWidget(label, row, 1)
            layout.addWidget(slider, row, 2)
            layout.addWidget(value, row, 3)
            self.sliders[name] = slider
        go = QPushButton("Walk")
        go.setToolTip("walk at the sliders' velocity")
        go.clicked.connect(self.walk_from_sliders)
        layout.addWidget(go, 0, 4, 3, 1)
        go.setSizePolicy(go.sizePolicy().horizontalPolicy(), QSizePolicy.Policy.Expanding)
        self.buttons["Walk"] = go

    def _special_box(self) -> None:
        layout = self._group("Special action")
        self.special_box = QComboBox()
        self.special_box.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.special_box.setMinimumContentsLength(10)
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
        self.pan_box.setDecimals(1)
        self.pan_box.setSuffix("°")
        self.tilt_box = QDoubleSpinBox()
        self.tilt_box.setRange(-40.0, 60.0)
        self.tilt_box.setDecimals(1)
        self.tilt_box.setSuffix("°")
        go = QPushButton("Start")
        go.setToolTip("start the head path (look-at uses pan and tilt)")
        go.clicked.connect(self.start_head_path)
        self.buttons["Head path"] = go
        layout.addWidget(self.head_box, 0, 0, 1, 2)
        layout.addWidget(QLabel("pan"), 1, 0)
        layout.addWidget(self.pan_box, 1, 1)
        layout.addWidget(QLabel("tilt"), 2, 0)
        layout.addWidget(self.tilt_box, 2, 1)
        layout.addWidget(go, 0, 2, STRIP_ROWS, 1)
        go.setSizePolicy(go.sizePolicy().horizontalPolicy(), QSizePolicy.Policy.Expanding)

    def _push_controls(self, layout: QGridLayout) -> None:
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
        form.addWidget(QLabel("push"), 0, 0)
        form.addWidget(self.push_strength, 0, 1)
        form.addWidget(QLabel("dir"), 0, 2)
        form.addWidget(self.push_direction, 0, 3)
        form.addWidget(QLabel("lasts"), 1, 0)
        form.addWidget(self.push_duration, 1, 1)
        form.addWidget(QLabel("rise"), 1, 2)
        form.addWidget(self.push_rise, 1, 3)
        form.addWidget(push, 2, 0, 1, 4)
        layout.addLayout(form, 0, 1, STRIP_ROWS, 1)  # beside the body's column of buttons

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

