"""The headless connection without Qt: the in-process firmware (sim://) and the POSIX firmware
over a socket, parameters, variables, commands, the plots' acquisition, a live experiment,
reconnecting after the firmware is killed and restarted, a refused connect, and its events."""

from __future__ import annotations

import subprocess
import sys
import threading

from connection_support import call, result_of
from wait_support import wait_for_progress, wait_while_progressing

from firmware_bridge.errors import LinkError, TargetError
from workbench.acquire.acquisition import ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.model.commands import COMMANDS, PushSpec, available
from workbench.model.link_worker import LinkSettings, LinkState
from workbench.model.log_buffer import KIND_EVENT, KIND_FRAME
from workbench.model.records import Capability, HeadPath, LogLevel, ParamInfo
from workbench.tuning.experiments import StepSpec
from workbench.tuning.live import CancelToken


def connect(link, events, settings: LinkSettings, count: int = 1):
    link.connect(settings)
    events.wait_state(LinkState.CONNECTED, count)
    assert link.state is LinkState.CONNECTED
    return events.infos[-1]


def test_the_model_imports_no_qt() -> None:
    # In a fresh interpreter: pytest-qt has loaded Qt into this one.
    probe = ("import sys, workbench.model.connection, workbench.model.commands, "
             "workbench.model.records; sys.exit('PySide6' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", probe], timeout=60).returncode == 0


def test_sim_connect_delivers_events_on_the_link_thread(connection, sim_url) -> None:
    link, events = connection
    info = connect(link, events, LinkSettings(sim_url))
    assert events.kinds()[:2] == [LinkState.CONNECTING, LinkState.CONNECTED]
    assert events.threads == {"link-worker"}
    assert info is link.info and info.url == sim_url
    assert info.hello is not None and info.session is not None and info.program is not None
    for needed in (Capability.PARAMETERS, Capability.MOTION, Capability.SIMULATED_BODY,
                   Capability.STREAMING):
        assert info.capabilities & needed
    stats, _status = link.stats()
    assert stats is not None
    texts = [e.text for e in link.log.entries() if e.kind == KIND_EVENT]
    assert any(t.startswith(f"connected to {sim_url}") for t in texts)
    # The frame tap logged the handshake as it went over the wire.
    frames = [e.text for e in link.log.entries() if e.kind == KIND_FRAME]
    assert any("HELLO" in t and "PC → FW" in t for t in frames)
    assert any("HELLO reply" in t and "FW → PC" in t for t in frames)


def test_parameters_are_listed_set_saved_and_loaded(connection, sim_url) -> None:
    link, events = connection
    connect(link, events, LinkSettings(sim_url))
    params = result_of(link.list_params)
    assert params and all(isinstance(p, ParamInfo) for p in params)
    blink = next(p for p in params if p.name == "core.led_blink_ms")
    assert result_of(link.set_param, blink.id, 750) == 750
    assert result_of(link.get_param, "core.led_blink_ms") == 750
    assert result_of(link.read_path, "fw_led_blink_ms") == 750  # the variable behind it
    result_of(link.save_params)
    assert result_of(link.set_params, {"core.led_blink_ms": 600.0}) == {
        "core.led_blink_ms": 600.0}
    result_of(link.load_params)
    assert result_of(link.get_param, "core.led_blink_ms") == 750  # what was saved
    result_of(link.default_params)
    assert result_of(link.get_param, "core.led_blink_ms") == blink.default
    _result, error = call(link.set_param, blink.id, blink.maximum + 1)
    assert isinstance(error, TargetError)  # refused by the firmware, reported, link kept
    assert link.state is LinkState.CONNECTED


def test_variables_are_read_written_and_followed(connection, sim_url) -> None:
    link, events = connection
    info = connect(link, events, LinkSettings(sim_url))
    assert result_of(link.write_path, "fw_led_blink_ms", "0x123") == 0x123
    node = info.session.resolve("fw_led_blink_ms")
    address = info.session.runtime_address(node)
    (raw,) = result_of(link.read_ranges, [(address, 4)])
    assert int.from_bytes(raw, "little") == 0x123
    _result, error = call(link.write_path, "fw_led_blink_ms", "not a number")
    assert error is not None and result_of(link.read_path, "fw_led_blink_ms") == 0x123
    pointer = info.session.resolve("param_table[0]")
    pointee = result_of(link.follow, pointer)
    assert pointee.path.startswith("(*param_table[0])")
    name = result_of(link.read_path, "(*param_table[0]).name")
    assert isinstance(name, int) and name != 0  # a pointer found through a pointer
    used = int(result_of(link.read_path, "param_n"))
    assert used == len(result_of(link.list_params))
    _result, error = call(link.follow, info.session.resolve(f"param_table[{used}]"))
    assert error is not None and "NULL" in str(error)  # the first unused slot


def test_firmware_settings_and_status(connection, sim_url) -> None:
    link, events = connection
    connect(link, events, LinkSettings(sim_url))
    assert result_of(link.set_status_period, 250) == 250
    result_of(link.set_log_level, LogLevel.DEBUG)
    first = result_of(link.status).cycle_counter
    events.wait_for(lambda: result_of(link.status).cycle_counter > first)


def test_motion_commands_on_the_simulated_robot(connection, sim_url) -> None:
    link, events = connection
    info = connect(link, events, LinkSettings(sim_url))
    names = result_of(link.special_actions)
    assert len(names) >= 2 and "crouch" in names
    assert result_of(link.set_torque, True) is True
    vx, vy, vyaw = result_of(link.walk, 0.1, 0.0, 0.2)
    assert abs(vx - 0.1) < 1e-6 and vy == 0.0 and abs(vyaw - 0.2) < 1e-6
    events.wait_for(lambda: result_of(link.motion_state).walk_velocity[0] > 0.09)
    result_of(link.stop_motion)
    events.wait_for(lambda: result_of(link.motion_state).walk_velocity == (0.0, 0.0, 0.0))
    result_of(link.head_path, HeadPath(0))
    crouch = names.index("crouch")
    result_of(link.play_special, "crouch")
    events.wait_for(lambda: result_of(link.motion_state).special_playing == crouch)
    result_of(link.emergency_stop)
    # The body: what a hand does to the robot.
    world = info.robot.world
    result_of(link.lay_body, "back")
    result_of(link.reset_body)
    result_of(link.push, PushSpec(90.0, 2.0))
    assert world is info.robot.world  # the same body, pushed in place
    # Every button of the command bar runs through the connection and reports.
    for spec in available(info.capabilities):
        _result, error = call(lambda done, s=spec: s.action(link, done))
        assert error is None, f"{spec.label}: {error!r}"
    assert {s.label for s in available(info.capabilities)} == {s.label for s in COMMANDS}


def test_a_refused_push_and_a_body_missing_are_errors_not_crashes(connection, posix_on_port,
                                                                  posix_files) -> None:
    link, events = connection
    proc = posix_on_port()
    elf, map_path = posix_files
    info = connect(link, events, LinkSettings(proc.url, elf, map_path))
    assert info.robot is None and not info.capabilities & Capability.SIMULATED_BODY
    _result, error = call(link.push, PushSpec(0.0, 1.0))
    assert isinstance(error, ValueError) and "no simulated body" in str(error)
    assert link.state is LinkState.CONNECTED


def test_posix_firmware_over_a_socket_and_reconnect_after_a_restart(
        connection, posix_on_port, posix_files) -> None:
    link, events = connection
    proc = posix_on_port()
    elf, map_path = posix_files
    info = connect(link, events, LinkSettings(proc.url, elf, map_path))
    assert info.hello is not None and info.session is not None and not info.build_mismatch
    assert result_of(link.set_param, "core.led_blink_ms", 640) == 640
    assert result_of(link.read_path, "fw_led_blink_ms") == 640
    result_of(link.save_params)  # into the process's storage file: it survives the restart
    proc.kill()
    events.wait_state(LinkState.RECONNECTING)
    _result, error = call(link.get_param, "core.led_blink_ms")
    assert isinstance(error, LinkError)  # while the firmware is away: an error, at once
    proc.start()
    events.wait_state(LinkState.CONNECTED, 2)
    assert len(events.infos) == 2 and events.infos[1] is link.info
    assert events.infos[1].session is not info.session  # a new link, a new session
    assert events.infos[1].program is info.program  # the ELF is loaded once
    assert result_of(link.get_param, "core.led_blink_ms") == 640
    link.disconnect()
    events.wait_state(LinkState.DISCONNECTED)
    assert link.info is None


def test_a_failed_connect_is_reported_and_not_retried(connection) -> None:
    from gui_helpers import free_port

    link, events = connection
    url = f"socket://127.0.0.1:{free_port()}"  # nobody listens there
    link.connect(LinkSettings(url))
    events.wait_state(LinkState.DISCONNECTED)
    _state, message = events.states[-1]
    assert message not in ("", "disconnected")  # the reason, for the window to show
    assert any(message in e.text for e in link.log.entries() if e.kind == KIND_EVENT)
    assert link.settings is None  # a first connect that fails is not retried
    _result, error = call(link.list_params)
    assert isinstance(error, LinkError) and "not connected" in str(error)


def test_results_go_through_the_delivery_hook_and_keyed_requests_coalesce(
        connection, sim_url) -> None:
    link, events = connection
    connect(link, events, LinkSettings(sim_url))
    delivered: list[str] = []
    link.deliver_with(lambda done, result, error: (delivered.append("hook"),
                                                   done(result, error)))
    # Hold the link thread in a callback, queue three reads with one key, then let go: only
    # the last one runs (a periodic refresh never piles up behind a slow target).
    release, holding = threading.Event(), threading.Event()

    def hold(_result: object, _error: object) -> None:
        holding.set()
        release.wait(10)

    link.status(hold)
    assert holding.wait(10)
    replies: list[int] = []
    last = threading.Event()
    for n in range(3):
        link.read_path("fw_led_blink_ms",
                       lambda result, error, n=n: (replies.append(n), n == 2 and last.set()))
    for n in range(3):  # the same read under one key: replaced while queued
        link.read_ranges([], lambda result, error, n=n: (replies.append(10 + n),
                                                          n == 2 and last.set()), "refresh")
    release.set()
    assert last.wait(10)
    events.wait_for(lambda: len(replies) >= 4)
    assert sorted(replies) == [0, 1, 2, 12]
    assert delivered.count("hook") == 5


def test_plots_acquire_by_streaming_into_the_store(connection, sim_url) -> None:
    link, events = connection
    connect(link, events, LinkSettings(sim_url))
    store = SampleStore()
    assert link.plot_mode is None and link.plot_stats() is None
    specs = [ChannelSpec("sched_stats.cycle_counter"), ChannelSpec("fw_led_on", 2)]
    assert result_of(link.configure_plots, store, specs, 10.0) == "stream"
    assert link.plot_mode == "stream"
    events.wait_for(lambda: store.count("sched_stats.cycle_counter") > 20)
    stats = link.plot_stats()
    assert stats is not None and stats.channels == 2 and stats.lost == 0
    # Fewer channels: the store keeps only what is acquired.
    result_of(link.configure_plots, store, specs[:1], 10.0)
    assert "fw_led_on" not in store.keys()  # noqa: SIM118 - a SampleStore, not a dict
    _result, error = call(link.configure_plots, store, [ChannelSpec("no_such_var")], 10.0)
    assert error is not None
    link.stop_plots()
    assert link.plot_mode is None


def test_a_live_step_runs_while_other_requests_are_served(connection, sim_url) -> None:
    link, events = connection
    connect(link, events, LinkSettings(sim_url))
    finished = threading.Event()
    box: dict[str, object] = {}

    def done(run: object, error: object) -> None:
        box.update(run=run, error=error)
        finished.set()

    def cycles() -> int:
        return result_of(link.read_path, "sched_stats.cycle_counter")

    started = wait_for_progress(cycles, 1, "the simulated robot's first cycle")
    spec = StepSpec("robot_joints[3].offset_units", 10.0, 0.3, 0.3, 1.2)
    link.start_experiment(spec, done, cancel=CancelToken())
    # Served meanwhile: the run is on a thread of its own, not on the link thread.
    assert cycles() >= started
    # The run lasts 1.8 s of target time: as long as the firmware's cycles go on.
    wait_while_progressing(finished.is_set,
                           cycles, "the live step")
    assert box["error"] is None, box["error"]
    run = box["run"]
    assert run.label == spec.label and spec.variable in run.channels
    assert result_of(link.read_path, "robot_joints[3].offset_units") == 0  # restored


def test_an_experiment_that_cannot_start_reports_once(connection) -> None:
    link, _events = connection
    calls: list[object] = []
    finished = threading.Event()
    link.start_experiment(StepSpec("balance.output_limit", 0.1),
                          lambda run, error: (calls.append(error), finished.set()))
    assert finished.wait(10)
    assert len(calls) == 1 and isinstance(calls[0], LinkError)


def test_the_watch_list_refreshes_through_one_read(connection, sim_url) -> None:
    from workbench.model.watch import WatchList

    link, events = connection
    info = connect(link, events, LinkSettings(sim_url))
    result_of(link.write_path, "fw_led_blink_ms", "321")
    watch = WatchList()
    watch.bind(info.program)
    watch.add_paths(["fw_led_blink_ms", "sched_stats"])
    plan = watch.plan(info.session)
    assert plan is not None and len(plan.ranges) < len(watch.entries)  # neighbours merged
    watch.apply(info.session, plan, result_of(link.read_ranges, plan.ranges))
    blink = next(e for e in watch.entries if e.path == "fw_led_blink_ms")
    assert blink.value == 321 and blink.error is None
    counter = next(e for e in watch.entries if e.path == "sched_stats.cycle_counter")
    assert counter.value > 0
