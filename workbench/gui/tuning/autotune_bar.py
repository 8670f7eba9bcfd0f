"""The tuning panel's *Auto-tune* row: the search's settings, its progress and its result.

Settings: the budget (evaluations), the optimiser (Nelder-Mead, the panel's default, or CMA-ES,
whose generations a pool or a cluster evaluates side by side), the number of drawn training
pushes beyond the documented six (``--disturbances``), and where the evaluations run: in the
job's child process, on a local pool of *workers* processes, or on a Dask cluster when a
scheduler address (``tcp://HOST:PORT``) is given. ``job(names, start)`` turns them into the
worker's job (``workbench.tuning.worker``). While the job runs, every evaluation moves the
progress bar and shows its own cost beside the best so far; the result line gives the costs
before and after on the training and held-out pushes. The buttons (*Auto-tune*, *Cancel*,
*Apply best*) are the panel's to connect; *Cancel* also stops the panel's other jobs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from workbench.tuning import runs as run_text

OPTIMIZERS = (("Nelder-Mead", "nelder-mead"), ("CMA-ES", "cma"))


class AutoTuneBar(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.budget = QSpinBox()
        self.budget.setRange(1, 10_000)
        self.budget.setValue(30)
        self.optimizer = QComboBox()
        for label, name in OPTIMIZERS:
            self.optimizer.addItem(label, name)
        self.optimizer.setToolTip("CMA-ES evaluates a generation at a time: in parallel on "
                                  "workers or a cluster")
        self.disturbances = QSpinBox()
        self.disturbances.setRange(0, 10_000)
        self.disturbances.setToolTip("training pushes drawn beyond the documented six, with "
                                     "small body variations (seeded; never near a held-out one)")
        self.workers = QSpinBox()
        self.workers.setRange(1, 64)
        self.workers.setToolTip("evaluations side by side on a local process pool "
                                "(1: in the job's own process)")
        self.scheduler = QLineEdit()
        self.scheduler.setPlaceholderText("tcp://HOST:PORT (optional)")
        self.scheduler.setToolTip("a Dask scheduler: the evaluations run on its cluster "
                                  "(workers with one thread each)")
        self.scheduler.textChanged.connect(
            lambda text: self.workers.setEnabled(not text.strip()))
        self.tune_button = QPushButton("Auto-tune")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.apply_best_button = QPushButton("Apply best")
        self.apply_best_button.setEnabled(False)
        self.progress = QProgressBar()
        self.progress.setFormat("%v/%m")
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.evaluation = QLabel("")  # the last evaluation's cost
        self.status = QLabel("")  # the best so far, then the result
        # Two rows, so that the panel is no wider than its other rows make it.
        settings, progress = QHBoxLayout(), QHBoxLayout()
        for w in (QLabel("Auto-tune: budget"), self.budget, self.optimizer, QLabel("+ pushes"),
                  self.disturbances, QLabel("workers"), self.workers, QLabel("cluster"),
                  self.scheduler):
            settings.addWidget(w)
        settings.addStretch(1)
        for w in (self.tune_button, self.cancel_button, self.apply_best_button, self.progress,
                  self.evaluation, self.status):
            progress.addWidget(w)
        progress.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(settings)
        layout.addLayout(progress)

    def job(self, controllers: list[str], start: Mapping[str, float] | None) -> dict[str, Any]:
        """The worker's tune job for these settings."""
        job: dict[str, Any] = {
            "kind": "tune", "controllers": controllers, "budget": self.budget.value(),
            "start": dict(start) if start is not None else None,
            "optimizer": self.optimizer.currentData(),
            "disturbances": self.disturbances.value(), "workers": self.workers.value()}
        scheduler = self.scheduler.text().strip()
        if scheduler:
            job["scheduler"] = scheduler
            job["workers"] = 1
        return job

    def started(self) -> None:
        self.progress.setRange(0, self.budget.value())
        self.progress.setValue(0)
        self.evaluation.setText("")
        self.status.setText("starting…")

    def show_progress(self, payload: Mapping[str, Any]) -> None:
        self.progress.setRange(0, int(payload["budget"]))
        self.progress.setValue(int(payload["evaluations"]))
        self.evaluation.setText(run_text.evaluation_text(payload))
        self.status.setText(run_text.progress_text(payload))
        self.apply_best_button.setEnabled(True)

    def show_result(self, payload: Mapping[str, Any]) -> None:
        self.progress.setValue(min(self.progress.maximum(), int(payload["evaluations"])))
        self.status.setText(run_text.tuned_text(payload))
        self.apply_best_button.setEnabled(True)

    def show_error(self, text: str) -> None:
        self.status.setText(text)
