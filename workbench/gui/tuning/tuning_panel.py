"""The tuning panel: the firmware's controllers as spin boxes and sliders, runs, auto-tuning.

A thin view over ``workbench.tuning``: on connect it lists the parameters, discovers the
controllers (``controllers.discover``) and builds one row per gain, bounded by the registered
range; an edit goes through ``GainEditor`` (clamping, linked partners, undo) and the writes it
returns are sent at once on the link worker. Partners (left/right, pitch/roll) get a link box.
Gain sets are saved to and loaded from ``GainSetStore`` and compared side by side with the
target's gains (``tuning_compare``). A step or pulse (on a parameter or a variable by C path)
runs live on the connected target on a thread of its own (``live.run_live``, recorded by
streaming), as does a push on a connected ``sim://`` (the robot view shows it); a push can
instead run headless in a child process, like the auto-tuner (``BackgroundJob``), because this
process's one simulated robot is the window's. Every finished run is overlaid on the plot (the
chosen channel, against the time since its event) and added to the runs table with its
metrics and gain set; runs export as CSV.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QHBoxLayout,
    QInputDialog,
    QLabel,
    QPushButton,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from workbench.model.commands import DEFAULT_PUSH_NS
from workbench.tuning import controllers as ctl
from workbench.tuning import live
from workbench.tuning import runs as run_text
from workbench.tuning.background import BackgroundJob
from workbench.tuning.editor import GainEditor
from workbench.tuning.experiments import PushSpec, Run, Spec, StepSpec, write_csv
from workbench.tuning.gainsets import GainSet, GainSetError, GainSetStore

from ..link_bridge import LinkBridge
from .autotune_bar import AutoTuneBar
from .gain_rows import GainGrid, GainRow, RowsScroll
from .runs_view import RunsView
from .tuning_compare import CompareDialog

PUSH_S = 0.1  # the experiment's push lasts this long; the dock asks for its impulse
GAINS_SHARE = (2, 3)  # the gain rows' and the runs' parts of the panel's height at first
STEP_SUGGESTIONS = ("balance.output_limit", "robot_joints[3].offset_units")


class TuningPanel(QWidget):
    message = Signal(str)
    run_added = Signal(object)  # a finished Run (live or headless), as it joins the table
    _job_event = Signal(str, object)  # kind, payload: from the job's reader thread

    def __init__(self, bridge: LinkBridge, parent: QWidget | None = None,
                 store: GainSetStore | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.store = store or GainSetStore()
        self.editor: GainEditor | None = None
        self.controllers: list[ctl.Controller] = []
        self.rows: dict[str, GainRow] = {}
        self.link_boxes: dict[tuple[str, str], QCheckBox] = {}
        self.runs: list[Run] = []
        self.job: BackgroundJob | None = None
        self.best_gains: dict[str, float] | None = None
        self.live_token: live.CancelToken | None = None  # the live run in progress
        self.current_set: str | None = None  # the gain set loaded or saved, until an edit
        self.compare_dialog: CompareDialog | None = None
        # Called with each background job before it starts, and may add to it (a running
        # recording gives an auto-tune job its "record_dir").
        self.job_hooks: list[Callable[[dict[str, Any]], None]] = []
        self._job_event.connect(self._on_job_event, Qt.ConnectionType.QueuedConnection)

        buttons = QHBoxLayout()
        self.action_buttons: dict[str, QPushButton] = {}
        for label, slot in (("Refresh", self.refresh), ("Undo", self.undo), ("Redo", self.redo),
                            ("Defaults", self.revert), ("Store to target", self.store_target),
                            ("Save set…", self._save_set_dialog),
                            ("Load set…", self._load_set_dialog),
                            ("Compare sets…", self.open_compare)):
            button = QPushButton(label)
            button.clicked.connect(slot)
            buttons.addWidget(button)
            self.action_buttons[label] = button
        buttons.addStretch(1)
        self.gain_area = QWidget()
        self.gain_grid = GainGrid(self.gain_area, self.edit, self.set_linked)

        experiment = QHBoxLayout()
        # One unit for a push across the window: the impulse in N·s, as the command bar's
        # (the experiment's force is that impulse over its 0.1 s).
        self.push_impulse = QDoubleSpinBox()
        self.push_impulse.setRange(0.0, 50.0)
        self.push_impulse.setSingleStep(0.5)
        self.push_impulse.setValue(DEFAULT_PUSH_NS)
        self.push_impulse.setSuffix(" N·s")
        self.push_impulse.setToolTip(f"impulse, delivered over {PUSH_S:g} s")
        self.push_direction = QDoubleSpinBox()
        self.push_direction.setRange(-360.0, 360.0)
        self.push_direction.setSuffix(" °")
        self.push_at = QDoubleSpinBox()
        self.push_at.setRange(0.0, 10.0)
        self.push_at.setValue(1.0)
        self.push_at.setSuffix(" s")
        self.walking = QCheckBox("walking")
        self.push_live = QCheckBox("live")
        self.push_live.setChecked(True)
        self.push_live.setToolTip("push the connected simulated robot (the robot view shows "
                                  "it); off: a fresh robot in a child process")
        self.run_button = QPushButton("Run push")
        self.run_button.clicked.connect(self.run_push)
        export = QPushButton("Export runs…")
        export.clicked.connect(self._export_dialog)
        for w in (QLabel("Push"), self.push_impulse, QLabel("dir"), self.push_direction,
                  QLabel("at"), self.push_at, self.walking, self.push_live, self.run_button,
                  export):
            experiment.addWidget(w)
        experiment.addStretch(1)

        step = QHBoxLayout()
        self.step_variable = QComboBox()
        self.step_variable.setEditable(True)
        self.step_variable.setMinimumContentsLength(24)
        self.step_variable.setToolTip("a parameter name or a variable's C path on the target")
        self.step_variable.addItems(list(STEP_SUGGESTIONS))
        self.step_amplitude = QDoubleSpinBox()
        self.step_amplitude.setRange(-1e6, 1e6)
        self.step_amplitude.setDecimals(4)
        self.step_amplitude.setValue(-0.05)
        self.step_duration = QDoubleSpinBox()
        self.step_duration.setRange(0.0, 60.0)
        self.step_duration.setDecimals(2)
        self.step_duration.setSuffix(" s")
        self.step_duration.setSpecialValueText("step")  # 0: a step (kept), else a pulse
        self.step_seconds = QDoubleSpinBox()
        self.step_seconds.setRange(0.2, 60.0)
        self.step_seconds.setValue(2.0)
        self.step_seconds.setSuffix(" s")
        self.step_button = QPushButton("Run step")
        self.step_button.clicked.connect(self.run_step)
        for w in (QLabel("Step"), self.step_variable, QLabel("by"), self.step_amplitude,
                  QLabel("pulse"), self.step_duration, QLabel("record"), self.step_seconds,
                  self.step_button):
            step.addWidget(w)
        step.addStretch(1)

        # The Auto-tune row; its widgets keep their old names on the panel too.
        self.autotune = bar = AutoTuneBar()
        self.budget, self.tune_button = bar.budget, bar.tune_button
        self.cancel_button, self.apply_best_button = bar.cancel_button, bar.apply_best_button
        self.tune_status = bar.status
        self.tune_button.clicked.connect(self.start_tuning)
        self.cancel_button.clicked.connect(self.cancel_job)
        self.apply_best_button.clicked.connect(self.apply_best)

        self.runs_view = RunsView()
        self.plot, self.plot_channel = self.runs_view.plot, self.runs_view.channel
        self.table, self.run_status = self.runs_view.table, self.runs_view.status
        self.plot_channel.currentTextChanged.connect(lambda _t: self._redraw())
        # The gain rows scroll: as many as the firmware has controllers, they must not take
        # the height the runs' plot and metrics need. A splitter shares the height between
        # them (the runs get the larger part) and lets the user move the border.
        self.gain_scroll = gain_scroll = RowsScroll(self.gain_area)
        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.splitter.setChildrenCollapsible(False)
        self.splitter.addWidget(gain_scroll)
        self.splitter.addWidget(self.runs_view)
        self.splitter.setStretchFactor(0, GAINS_SHARE[0])
        self.splitter.setStretchFactor(1, GAINS_SHARE[1])
        self.splitter.setSizes(list(GAINS_SHARE))  # scaled to the splitter's height
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(buttons)
        layout.addLayout(experiment)
        layout.addLayout(step)
        layout.addWidget(bar)
        layout.addWidget(self.splitter, 1)

    # ----- controllers -----
    def refresh(self) -> None:
        self.connection.list_params(self._listed)

    def _listed(self, infos: Any, error: BaseException | None) -> None:
        if error is not None:
            self.message.emit(f"controllers not read: {error}")
            return
        self.show_controllers(ctl.discover(infos), {i.name: float(i.value) for i in infos})
        typed = self.step_variable.currentText()
        names = [i.name for i in infos if not i.read_only and i.type.name != "BOOL"]
        self.step_variable.clear()
        self.step_variable.addItems(list(dict.fromkeys([*STEP_SUGGESTIONS, *names])))
        self.step_variable.setEditText(typed)

    def show_controllers(self, found: list[ctl.Controller], values: dict[str, float]) -> None:
        self.controllers = found
        self.editor = GainEditor(found, values) if found else None
        self.gain_grid.show_controllers(found, self.editor.values if self.editor else {})
        self.rows, self.link_boxes = self.gain_grid.rows, self.gain_grid.link_boxes
        self.gain_scroll.updateGeometry()  # its size hint follows the rows

    def set_linked(self, a: str, b: str, on: bool) -> None:
        if self.editor is not None:
            self.editor.link(a, b, on)

    # ----- edits (applied live) -----
    def edit(self, name: str, value: float) -> None:
        if self.editor is not None:
            self.current_set = None
            self._send(self.editor.set(name, value))

    def undo(self) -> None:
        if self.editor is not None:
            self._send(self.editor.undo())

    def redo(self) -> None:
        if self.editor is not None:
            self._send(self.editor.redo())

    def revert(self) -> None:
        if self.editor is not None:
            self._send(self.editor.revert_to_defaults())

    def apply_values(self, values: dict[str, float], label: str) -> None:
        if self.editor is None:
            return
        known = {n: v for n, v in values.items() if n in self.editor.gains}
        self._send(self.editor.set_many(known, label))

    def _send(self, writes: dict[str, float]) -> None:
        self.gain_grid.show_values(writes)
        if writes:
            self.connection.set_params(writes, self._sent)

    def _sent(self, stored: Any, error: BaseException | None) -> None:
        if error is not None:
            self.message.emit(f"gain not set: {error}")
            self.refresh()  # show what the firmware really holds
            return
        assert self.editor is not None
        for name, value in stored.items():
            self.editor.confirm(name, value)
        self.gain_grid.show_values(stored)

    def store_target(self) -> None:
        self.connection.save_params(lambda _r, e: self.message.emit(
            f"gains not stored: {e}" if e else "gains stored on the target"))

    # ----- gain sets -----
    def save_set(self, name: str) -> None:
        if self.editor is None:
            return
        try:
            path = self.store.save(GainSet(name, self.editor.snapshot(), "from the panel"))
        except GainSetError as exc:
            self.message.emit(str(exc))
            return
        self.current_set = name
        self.message.emit(f"gain set {name!r} saved to {path}")

    def load_set(self, name: str) -> None:
        try:
            self.apply_values(self.store.load(name).values, f"load {name}")
        except GainSetError as exc:
            self.message.emit(str(exc))
            return
        self.current_set = name

    def open_compare(self) -> CompareDialog:
        """The compare view (non-modal): saved sets and the gains the target holds now."""
        if self.compare_dialog is not None:
            self.compare_dialog.close()  # a fresh one lists the sets saved since
        self.compare_dialog = CompareDialog(
            self.store, lambda: self.editor.snapshot() if self.editor else None, self)
        self.compare_dialog.show()
        return self.compare_dialog

    def _save_set_dialog(self) -> None:
        name, ok = QInputDialog.getText(self, "Save gain set", "Name:")
        if ok and name.strip():
            self.save_set(name.strip())

    def _load_set_dialog(self) -> None:
        names = self.store.names()
        if not names:
            self.message.emit(f"no gain sets in {self.store.folder}")
            return
        name, ok = QInputDialog.getItem(self, "Load gain set", "Set:", names, 0, False)
        if ok:
            self.load_set(name)

    # ----- background jobs: push runs and auto-tuning -----
    def _start(self, job: dict[str, Any]) -> None:
        if self.job is not None and self.job.running:
            self.message.emit("a tuning job is already running")
            return
        for hook in self.job_hooks:
            hook(job)
        self.job = BackgroundJob(
            job, on_progress=lambda p: self._job_event.emit("progress", p),
            on_result=lambda r: self._job_event.emit(job["kind"], r),
            on_error=lambda e: self._job_event.emit("error", e))
        self.job.start()
        self.cancel_button.setEnabled(True)

    def run_push(self) -> None:
        spec = PushSpec(self.push_impulse.value() / PUSH_S, self.push_direction.value(), PUSH_S,
                        self.push_at.value(), self.push_at.value() + 2.0,
                        self.walking.isChecked())
        info = self.bridge.info
        if self.push_live.isChecked() and info is not None and info.robot is not None:
            self.run_live(spec)
            return
        gains = self.editor.snapshot() if self.editor is not None else {}
        self._start({"kind": "experiment", "spec": {"kind": "PushSpec", **spec.__dict__},
                     "gains": gains})

    def run_step(self) -> None:
        duration = self.step_duration.value()
        seconds = self.step_seconds.value()
        try:
            spec = StepSpec(self.step_variable.currentText().strip(),
                            self.step_amplitude.value(), duration or None,
                            min(0.5, seconds / 4), seconds)
        except ValueError as exc:
            self.message.emit(f"step not run: {exc}")
            return
        self.run_live(spec)

    def run_live(self, spec: Spec) -> None:
        """Run ``spec`` on the connected target, on a thread of its own; the GUI never waits."""
        if self.live_token is not None:
            self.message.emit("an experiment is already running on the target")
            return
        if self.bridge.info is None:
            self.message.emit("experiments need a connected target")
            return
        token = live.CancelToken()
        self.live_token = token
        gain_set = self.current_set

        def finished(run: Any, error: BaseException | None) -> None:
            if run is not None:
                run.summary["gain_set"] = gain_set
            self._live_done(run, error)

        self.run_status.setText(f"running: {spec.label}…")
        self.cancel_button.setEnabled(True)
        # On a thread of its own: the link goes on serving the watch list, the tree and gain
        # edits while the run lasts.
        self.connection.start_experiment(
            spec, finished, controllers=list(self.controllers),
            gains=self.editor.snapshot() if self.editor is not None else None, cancel=token)

    def _live_done(self, run: Any, error: BaseException | None) -> None:
        self.live_token = None
        self.cancel_button.setEnabled(self.job is not None and self.job.running)
        if error is not None:
            self.run_status.setText(f"run failed: {error}")
            self.message.emit(f"experiment: {error}")
            return
        self.run_status.setText(f"done: {run.label}")
        self.add_run(run)

    def start_tuning(self) -> None:
        if self.job is not None and self.job.running:
            self.message.emit("a tuning job is already running")
            return
        self.best_gains = None
        self.autotune.started()
        self._start(self.autotune.job([c.name for c in self.controllers],
                                      self.editor.snapshot() if self.editor is not None else None))

    def cancel_job(self) -> None:
        if self.live_token is not None:
            self.live_token.cancel()  # the run restores what it changed, then reports
        if self.job is not None:
            self.job.cancel()

    def apply_best(self) -> None:
        if self.best_gains:
            self.apply_values(self.best_gains, "auto-tuned")

    def _on_job_event(self, kind: str, payload: Any) -> None:
        if kind == "progress":
            self.best_gains = payload["best_gains"]
            self.autotune.show_progress(payload)
            return
        self.cancel_button.setEnabled(False)
        if kind == "error":
            self.autotune.show_error(str(payload))
            self.message.emit(f"tuning job: {payload}")
        elif kind == "tune":
            self.best_gains = payload["gains"]
            self.autotune.show_result(payload)
        elif kind == "experiment":
            self.add_run(run_text.run_from_json(payload))

    def add_run(self, run: Run) -> None:
        run.summary.setdefault("gain_set", self.current_set)
        self.runs.append(run)
        self.runs_view.offer_channels(run)
        self._redraw()
        self.run_added.emit(run)

    def _redraw(self) -> None:
        self.runs_view.show_runs(self.runs)

    def _export_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Export runs", "runs.csv", "CSV (*.csv)")
        if path:
            try:
                write_csv(self.runs, path)
            except OSError as exc:
                self.message.emit(f"runs not exported: {exc}")

    def shutdown(self) -> None:
        if self.live_token is not None:
            self.live_token.cancel()
        if self.job is not None:
            self.job.cancel()
