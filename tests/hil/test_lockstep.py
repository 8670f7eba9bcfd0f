"""The Cortex-M build on QEMU drives the MuJoCo body in virtual-time lockstep.

Short runs by default (a stand, a short walk, a repeat of the same run, the layout of the
board's lockstep block); the full scenarios of the issue are in ``test_scenarios_cortex_m``.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from firmware_bridge.hil import hil_robot, layout
from firmware_bridge.hil.board import elapsed_counts, elf_symbols
from firmware_bridge.hil.port import hil_url
from firmware_bridge.qemu import CortexMImage
from firmware_bridge.schemes import open_target
from workbench import sim
from workbench.cli import main


def test_the_lockstep_block_matches_the_image(hil_image: CortexMImage) -> None:
    symbols = elf_symbols(hil_image.elf, ("cm_hil", "cm_hil_stop"))
    assert symbols["cm_hil"][1] == layout.SIZE
    # The breakpoint is alone on its page: QEMU single-steps blocks sharing it with code.
    assert symbols["cm_hil_stop"][0] % 4096 == 0


def test_board_time_wraps_with_timer_0_and_never_steps_back() -> None:
    assert elapsed_counts(0xFFFFFFFF, 0xFFFFFFFF - 250_000) == 250_000  # 10 ms
    assert elapsed_counts(100, 0xFFFFFFFF - 99) == 200  # across timer 0's wrap
    # A stop whose timer read an interrupt's stop overtook reports an earlier time: no wrap.
    assert elapsed_counts(1_000_000, 1_000_050) == 0


def test_stand_on_the_cortex_m_build(hil_image: CortexMImage) -> None:
    result = sim.run(sim.load("stand"), seconds=1.5, platform="cortex-m", elf=hil_image.elf)
    m = result.metrics
    assert result.passed, result.checks
    assert m["platform"] == "cortex-m" and m["icount_shift"] == 5
    assert not m["fell"] and m["max_tilt_deg"] < 2.0
    assert m["overruns"] == 0
    # The servos answered the board's queries over its UARTs (replies per 10 ms cycle).
    assert m["status_queries_per_cycle"] > 10
    assert min(m["bus_packets"]) > 150 * 10
    assert m["realtime_factor"] > 0


def test_a_short_walk_moves_forward(hil_image: CortexMImage) -> None:
    result = sim.run(sim.load("walk-forward"), seconds=3.0, platform="cortex-m",
                     elf=hil_image.elf)
    m = result.metrics
    assert not m["fell"]
    assert m["distance_m"] > 0.1, m["distance_m"]  # sim:// walks 0.147 m in these 3 s
    assert abs(m["heading_change_deg"]) < 10
    # The walk's targets as the cycle left them: smooth, as on sim:// (the zigzag's limit).
    assert m["max_motion_accel"] < 500, m["max_motion_accel"]


def test_the_same_seed_gives_the_same_run(hil_image: CortexMImage) -> None:
    """Virtual time: the run depends on the image and the seed, not on the host's speed."""
    runs = [sim.run(sim.load("walk-forward"), seconds=0.6, platform="cortex-m",
                    elf=hil_image.elf, record_states=True) for _ in range(2)]
    first, second = (r.states for r in runs)
    assert first is not None and second is not None and len(first) == 60
    np.testing.assert_array_equal(first, second)
    for name in ("max_tilt_deg", "gyro_rms", "status_queries_per_cycle", "bus_packets",
                 "board_halts"):
        assert runs[0].metrics[name] == runs[1].metrics[name], name


def test_the_link_answers_over_the_pc_uart(hil_image: CortexMImage) -> None:
    with hil_robot(hil_image.elf) as (robot, link):
        assert link.hello.firmware_name == "humanoid-core"
        before = robot.time_us()
        status = link.status()
        seen = robot.cycles
        steps: list[int] = []  # the hook a live experiment's ground truth hangs on
        robot.after_step = lambda r: steps.append(r.time_us())
        asked = robot._target_cycles + 5
        robot.advance_us(50_000)
        robot.after_step = None
        # On to the boundary 50 ms after the last one asked for (a request's reply may have
        # taken the board past one already: the timeline stays the scenario's), and the
        # firmware ran the cycles the host stopped at: as many, or one fewer when the first
        # reply (its counter read before) was taken at a cycle's stop.
        assert robot.cycles == asked
        ran = robot.cycles - seen
        assert link.status().cycle_counter - status.cycle_counter in (ran - 1, ran)
        assert ran in (4, 5)
        # One call per 2 ms physics step, on the firmware's clock (the board's timer).
        assert 5 * ran - 2 <= len(steps) <= 5 * ran + 1 and steps == sorted(steps), (ran, steps)
        assert all(1_500 < b - a < 2_600 for a, b in itertools.pairwise(steps)), steps
        assert before <= steps[0] and robot.time_us() - before >= 10_000 * ran - 2_000
        assert link.param_get("robot.servo_reply_timeout_us") == 600


def test_a_burst_of_requests_costs_the_board_no_control_cycle(hil_image: CortexMImage) -> None:
    """The PC's pipelined parameter list (one request per parameter, sent at once) is served
    between control cycles: the firmware handles a due cycle before the rest of the burst."""
    with open_target(hil_url(hil_image.elf), timeout=10.0) as target:
        before = target.status.get().overruns
        assert len(target.params.list()) > 200
        assert target.status.get().overruns == before  # 14 when the burst went first


def test_an_unknown_platform_is_refused() -> None:
    with pytest.raises(sim.ScenarioError, match="unknown platform"):
        sim.run(sim.load("stand"), seconds=0.1, platform="avr")


def test_the_command_line_runs_a_scenario_on_the_board(hil_image: CortexMImage,
                                                       capsys: pytest.CaptureFixture) -> None:
    assert main(["sim", "run", "stand", "--seconds", "0.3", "--platform", "cortex-m",
                 "--elf", str(hil_image.elf), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["platform"] == "cortex-m" and report["passed"] and not report["fell"]
    assert report["seconds"] == 0.3 and report["board_max_cycle_ms"] > 0
