"""The tuning panel's Auto-tune row on real widgets: progress per evaluation, the best cost so
far, the result, and the evaluations on a Dask cluster when a scheduler address is given.

The panel runs its search in a child process (``BackgroundJob``), which runs the simulated
robot itself; no window or link is needed for that, so the panel stands alone here with the
controllers the simulated firmware registers. The child's work is what takes time: the
deadline counts wall time less what the child was kept waiting for a CPU.
"""

from __future__ import annotations

import contextlib
import time
import types
from pathlib import Path
from typing import Any

import pytest

from firmware_bridge.native import SIM_LIBRARY
from workbench.gui.tuning.tuning_panel import TuningPanel
from workbench.tuning import controllers, simrun
from workbench.tuning.gainsets import GainSetStore

JOB_ALLOWANCE_S = 240.0  # of CPU time given to the child, far above the few seconds it needs


def child_waited_s(pid: int) -> float:
    """Seconds the child's threads were kept waiting for a CPU (the longest of theirs)."""
    waits = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            waits.append(int((task / "schedstat").read_text().split()[1]) / 1e9)
        except (OSError, IndexError):
            continue
    return max(waits, default=0.0)


def wait_for_job(qtbot, panel: TuningPanel) -> None:
    job = panel.job
    assert job is not None and job._process is not None
    pid, t0, waited = job._process.pid, time.monotonic(), 0.0
    while not job.done.is_set():
        with contextlib.suppress(OSError):  # else the child has ended
            waited = child_waited_s(pid)
        assert time.monotonic() - t0 - waited < JOB_ALLOWANCE_S, "the tuning job hangs"
        qtbot.wait(50)
    qtbot.wait(50)  # the job's last report, posted to the GUI thread


@pytest.fixture
def panel(qtbot, native_file, tmp_path) -> TuningPanel:
    library = native_file(SIM_LIBRARY)
    found = controllers.discover(simrun.parameter_infos(library))
    # No link: the auto-tuner does not use one.
    widget = TuningPanel(types.SimpleNamespace(connection=None), store=GainSetStore(tmp_path))
    qtbot.addWidget(widget)
    widget.controllers = controllers.select(found, ["ankle_pitch"])  # its Kp and Kd
    widget.show()
    yield widget
    widget.shutdown()


def record_events(panel: TuningPanel) -> list[tuple[str, Any, int, str, str]]:
    """Each report as the panel has shown it: kind, payload, the bar's value, both labels.
    Connected after the panel's own slot, so it sees the widgets that slot updated."""
    seen: list[tuple[str, Any, int, str, str]] = []
    bar = panel.autotune
    panel._job_event.connect(lambda kind, payload: seen.append(
        (kind, payload, bar.progress.value(), bar.evaluation.text(), bar.status.text())))
    return seen


def test_auto_tune_shows_every_evaluation_and_the_best_cost_so_far(qtbot, panel) -> None:
    bar = panel.autotune
    bar.budget.setValue(4)
    bar.optimizer.setCurrentIndex(bar.optimizer.findData("cma"))
    seen = record_events(panel)
    panel.tune_button.click()
    assert panel.cancel_button.isEnabled() and bar.progress.maximum() == 4
    wait_for_job(qtbot, panel)
    progress = [s for s in seen if s[0] == "progress"]
    assert [p[1]["evaluations"] for p in progress] == [1, 2, 3, 4]
    best = float("inf")
    for _kind, payload, value, evaluation, status in progress:
        best = min(best, payload["cost"])
        assert value == payload["evaluations"]  # the bar moved with this evaluation
        assert evaluation == f"evaluation {payload['evaluations']}: {payload['cost']:.3f}"
        assert payload["best_cost"] == best
        assert status == f"{payload['evaluations']}/4: best cost {best:.3f}"
    kind, result, _value, _evaluation, status = seen[-1]
    assert kind == "tune", seen[-1]
    assert result["optimizer"] == "cma" and result["executor"] == "in-process"
    assert result["tuned_cost"] == best and result["history"] == [p[1]["cost"] for p in progress]
    assert status.startswith(f"cost {result['default_cost']:.2f} → {best:.2f}; held-out ")
    assert not panel.cancel_button.isEnabled() and panel.apply_best_button.isEnabled()
    assert panel.best_gains == result["gains"]


def test_auto_tune_runs_its_evaluations_on_the_cluster_given(qtbot, panel) -> None:
    distributed = pytest.importorskip(
        "distributed", reason="the optional Dask extra is not installed: pip install .[cluster]")
    bar = panel.autotune
    bar.budget.setValue(2)
    bar.optimizer.setCurrentIndex(bar.optimizer.findData("cma"))
    bar.disturbances.setValue(1)
    seen = record_events(panel)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster, \
            distributed.Client(cluster.scheduler_address) as client:
        bar.scheduler.setText(cluster.scheduler_address)
        assert not bar.workers.isEnabled()  # the cluster replaces the local pool
        panel.tune_button.click()
        wait_for_job(qtbot, panel)
        done = client.run_on_scheduler(lambda dask_scheduler: dict(
            dask_scheduler.task_prefixes["evaluate_task"].state_counts)
            if "evaluate_task" in dask_scheduler.task_prefixes else {})
    kind, result = seen[-1][:2]
    assert kind == "tune", seen[-1]
    assert result["executor"] == f"Dask cluster at {cluster.scheduler_address}"
    assert result["training_pushes"] == 7 and result["evaluations"] == 2
    # Both evaluations and the two held-out ones ran on the cluster's worker.
    assert done.get("memory") == 4, done
    assert [s[1]["evaluations"] for s in seen if s[0] == "progress"] == [1, 2]
