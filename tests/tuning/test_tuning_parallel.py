"""The tuner's evaluations give the same costs in-process, on a process pool and on Dask.

Each evaluation builds its own simulated robot in whatever process runs it; these tests check
that the same gains and seed cost exactly the same there as here, a drawn disturbance with a
varied body among the pushes (nothing global leaks from one evaluation into the next or from
the caller into a worker), and that a whole search repeats exactly on a pool. Needs the
native build; the Dask test needs the optional ``distributed`` package (``pip install
.[cluster]``).
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.simbody.variations import BodyVariation
from workbench.tuning import autotune
from workbench.tuning.disturbances import Disturbance
from workbench.tuning.executors import InlineExecutor, evaluate_task, open_executor
from workbench.tuning.experiments import PushSpec
from workbench.tuning.search import tunable_gains

# The last one drawn, as --disturbances draws them: its own noise seed, a varied body.
PUSHES = (PushSpec(11.0, 0.0, 0.1, 0.5, 1.0), PushSpec(6.0, 90.0, 0.1, 0.5, 1.0, walking=True),
          Disturbance(PushSpec(10.0, 200.0, 0.1, 0.5, 1.0), 12345,
                      BodyVariation(1.03, 0.9, 1.2, 0.3, (1.0, -1.0, 0.0, 2.0, 0.0, -2.0))))
GAIN_SETS = (
    {"balance.ankle_pitch.kp": 0.03, "balance.ankle_pitch.kd": 0.0},
    {"balance.ankle_pitch.kp": 0.4, "balance.ankle_pitch.kd": 0.01},
    {"balance.ankle_pitch.kp": -0.2, "balance.ankle_pitch.kd": -0.05},  # falls, likely
)


@pytest.fixture
def library(native_file) -> Path:
    return native_file(SIM_LIBRARY)


def cli_tune(library: Path, *extra: str) -> dict:
    root = str(Path(__file__).resolve().parents[2])
    proc = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "tune", "--controllers", "ankle_pitch",
         "--budget", "2", "--seed", "2", "--json", *extra], capture_output=True, text=True,
        timeout=400, env={**os.environ, "PYTHONPATH": root,
                          "FIRMWARE_BRIDGE_NATIVE": str(library.parent)})
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@functools.cache
def _search(library: Path) -> autotune.TuneResult:
    _, gains = tunable_gains(["ankle_pitch"], library_path=library)
    return autotune.tune(gains, budget=2, seed=2, library_path=library, optimizer="cma")


@pytest.fixture
def in_process_search(library: Path) -> autotune.TuneResult:
    """What ``cli_tune`` searches, here (once per session): CMA-ES (two gains), the
    documented pushes."""
    return _search(library)


def same_search(out: dict, here: autotune.TuneResult) -> None:
    assert out["optimizer"] == "cma"
    assert out["history"] == here.history and out["gains"] == here.gains
    assert out["tuned_holdout_cost"] == here.tuned_holdout_cost


def costs_on(executor, library: Path, seed: int = 3) -> list[tuple[float, ...]]:
    futures = [executor.submit(evaluate_task, g, PUSHES, seed, str(library)) for g in GAIN_SETS]
    return [f.result().costs for f in futures]


def test_a_process_pool_gives_the_in_process_costs(library: Path) -> None:
    here = costs_on(InlineExecutor(), library)
    # Not all alike: the comparison below would not notice a worker that ignores the gains.
    assert len({c for c in here}) == len(GAIN_SETS)
    with open_executor(2) as pool:
        assert not isinstance(pool, InlineExecutor)
        there = costs_on(pool, library)
    assert there == here  # exactly, per disturbance
    assert costs_on(InlineExecutor(), library) == here  # and again here, after those runs


def test_a_search_repeats_exactly_on_a_pool(library: Path) -> None:
    _, gains = tunable_gains(["ankle_pitch"], library_path=library)
    kwargs = {"budget": 5, "seed": 1, "training": PUSHES[:1], "holdout": PUSHES[1:],
              "library_path": library, "optimizer": "cma"}
    here = autotune.tune(gains, **kwargs)
    with open_executor(2) as pool:
        there = autotune.tune(gains, executor=pool, **kwargs)
    assert there.history == here.history and len(here.history) == 5
    assert there.gains == here.gains
    assert there.tuned_holdout_cost == here.tuned_holdout_cost
    assert here.history[0] == here.default_cost


def test_cli_on_two_workers_searches_as_in_process(library: Path, in_process_search) -> None:
    same_search(cli_tune(library, "--workers", "2"), in_process_search)


def test_a_dask_cluster_gives_the_in_process_costs(library: Path, in_process_search) -> None:
    distributed = pytest.importorskip(
        "distributed", reason="the optional Dask extra is not installed: pip install .[cluster]")
    here = costs_on(InlineExecutor(), library)
    # One thread per worker: a process holds one simulated robot at a time. The dashboard on a
    # free port (None still means 8787: a second run on the machine made that a warning).
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster, \
            open_executor(scheduler=cluster.scheduler_address) as client:
        assert isinstance(client, distributed.Client)
        assert costs_on(client, library) == here
        same_search(cli_tune(library, "--scheduler", cluster.scheduler_address),
                    in_process_search)
