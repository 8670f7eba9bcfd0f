"""The fall matrix run as twelve parts on fresh robots: the same falls wherever the parts run.

``workbench.sim.parts`` hands each part of a scenario (the fall matrix's falls) to a
``concurrent.futures`` Executor as plain data; these tests check that the parts are the
matrix's own timeline, that an in-process run, a spawned 2-process pool and a Dask
``LocalCluster`` give exactly the same per-fall results, that the merged run meets the
scenario's expectations as the whole run does, and that the CLI's ``--workers`` reports the
same JSON keys and verdict as a whole run. Needs the native build; the Dask test needs the
optional ``distributed`` package (``pip install .[cluster]``).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import pytest

from workbench import sim as scenario
from workbench.cli import main
from workbench.sim import parts
from workbench.tuning.executors import InlineExecutor, open_executor


def test_the_fall_matrix_splits_into_one_part_per_fall() -> None:
    matrix = scenario.load("fall-matrix")
    pieces = parts.split(matrix)
    assert len(pieces) == 4 * len(scenario.FALL_MATRIX_FORCES_N)
    pushes = [a for a in matrix.actions if a.kind == "push"]
    for (start, part), push in zip(pieces, pushes, strict=True):
        assert part.seconds == 4.0 and part.expect == {}
        # The matrix's own push and reset, at the same place within the part.
        assert [(a.kind, a.at_s) for a in part.actions] == [("push", 0.5), ("reset", 2.5)]
        assert part.actions[0].value == push.value and start + 0.5 == push.at_s
    # Cut short: the parts up to there, the last one shortened.
    short = parts.split(matrix, 10.0)
    assert [(s, p.seconds) for s, p in short] == [(0.0, 4.0), (4.0, 4.0), (8.0, 2.0)]
    # A scenario without parts is one part, itself.
    [(start, whole)] = parts.split(scenario.load("stand"))
    assert start == 0.0 and whole.seconds == 10.0


def test_merged_parts_shift_times_sum_counts_and_chain_upright() -> None:
    def part(upright: float, fall: float | None, triggers: int) -> dict[str, Any]:
        episode = {"start_s": 0.5, "fall_s": fall, "impact_s": fall and fall + 0.1,
                   "reflex_s": fall and fall - 0.1}
        return {"fell": fall is not None, "fall_time_s": fall, "max_tilt_deg": 10.0 * triggers,
                "distance_m": upright, "displacement_m": [upright, 0.0], "min_height_m": 0.3,
                "heading_change_deg": 1.0, "turned_deg": 2.0, "gyro_rms": 3.0,
                "head_reflex_time_s": fall and fall - 0.1, "reflex_triggers": triggers,
                "impact_time_s": fall and fall + 0.1, "upright_s": upright,
                "max_joint_accel": 5.0, "max_motion_accel": 0.0,
                "falls": [episode] if fall is not None else [], "overruns": 0,
                "status_queries_per_cycle": 2.0, "realtime_factor": 9.0}

    merged = parts.merge([(0.0, 4.0, part(1.5, 0.8, 1)), (4.0, 4.0, part(4.0, None, 0)),
                          (8.0, 4.0, part(4.0, None, 2))], wall_s=2.0)
    assert merged["falls"] == [{"start_s": 0.5, "fall_s": 0.8, "impact_s": 0.9,
                                "reflex_s": 0.7}]
    assert merged["fall_time_s"] == 0.8 and merged["reflex_triggers"] == 3
    assert merged["max_tilt_deg"] == 20.0 and merged["turned_deg"] == 6.0
    # Upright through the last two parts and the end of the first.
    assert merged["upright_s"] == 9.5 and merged["distance_m"] == 4.0
    assert merged["reflex_before_impact"] is True and merged["min_reflex_lead_s"] == 0.2
    assert merged["gyro_rms"] == 3.0 and merged["realtime_factor"] == 6.0


@functools.cache
def _in_process(library: Path) -> scenario.ScenarioResult:
    return scenario.run_parts(scenario.load("fall-matrix"), library_path=library,
                              executor=InlineExecutor())


def same_result(a: scenario.ScenarioResult, b: scenario.ScenarioResult) -> None:
    assert a.metrics["falls"] == b.metrics["falls"]  # per fall, exactly
    wall = {"realtime_factor"}
    assert {k: v for k, v in a.metrics.items() if k not in wall} == \
        {k: v for k, v in b.metrics.items() if k not in wall}
    assert a.checks == b.checks


def test_fall_matrix_parts_give_the_same_falls_in_process_and_on_a_pool(
        sim_library: Path) -> None:
    here = _in_process(sim_library)
    falls = here.metrics["falls"]
    # The scenario's expectations hold as on one robot: every push topples it, the reflex
    # fires once per fall, after the push and no later than the impact.
    assert here.passed and len(falls) == 4 * len(scenario.FALL_MATRIX_FORCES_N)
    for fall in falls:
        assert fall["start_s"] <= fall["reflex_s"] <= fall["impact_s"], fall
    assert here.metrics["reflex_triggers"] == len(falls) and here.metrics["overruns"] == 0
    # Not twelve copies of one fall: the comparison below would not notice a worker that
    # ran the same part every time.
    assert len({round(f["fall_s"] - f["start_s"], 4) for f in falls}) > 3
    with open_executor(2) as pool:
        assert not isinstance(pool, InlineExecutor)
        there = scenario.run_parts(scenario.load("fall-matrix"), library_path=sim_library,
                                   executor=pool)
    same_result(there, here)
    # No executor: the same, one part after the other here.
    assert scenario.run_parts(scenario.load("fall-matrix"), library_path=sim_library,
                              seconds=8.0).metrics["falls"] == falls[:2]


def test_fall_matrix_parts_on_a_dask_cluster_give_the_in_process_falls(
        sim_library: Path) -> None:
    distributed = pytest.importorskip(
        "distributed", reason="the optional Dask extra is not installed: pip install .[cluster]")
    here = _in_process(sim_library)
    # One thread per worker: a process holds one simulated robot at a time.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster, \
            open_executor(scheduler=cluster.scheduler_address) as client:
        assert isinstance(client, distributed.Client)
        there = scenario.run_parts(scenario.load("fall-matrix"), library_path=sim_library,
                                   executor=client)
    same_result(there, here)


def test_cli_workers_reports_as_a_whole_run_does(sim_library: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "run", "fall-matrix", "--seconds", "8", "--json"]) == 1
    whole = json.loads(capsys.readouterr().out)
    assert main(["sim", "run", "fall-matrix", "--seconds", "8", "--json",
                 "--workers", "1"]) == 1
    split = json.loads(capsys.readouterr().out)
    # Same keys, same verdict (8 s hold two falls, not the twelve reflexes expected).
    assert list(split) == list(whole) and split["passed"] is whole["passed"] is False
    assert split["reflex_triggers"] == whole["reflex_triggers"] == 2
    assert [c["ok"] for c in split["checks"]] == [c["ok"] for c in whole["checks"]]
    assert [f["start_s"] for f in split["falls"]] == [0.5, 4.5]
    # The first part is the whole run's first 4 s, on the same seed.
    assert split["falls"][0] == whole["falls"][0]
    # Refused before anything runs.
    assert main(["sim", "run", "fall-matrix", "--workers", "0"]) == 1
    assert "--workers must be in 1..1024" in capsys.readouterr().err
    assert main(["sim", "run", "fall-matrix", "--workers", "2", "--platform", "cortex-m"]) == 1
    assert "sim platform only" in capsys.readouterr().err
