"""The ``sim://`` port as pyserial sees it: read timeouts, in_waiting, storage options, close."""

from __future__ import annotations

import time

import pytest
import serial
from bridge_support import sim_url
from load_support import ThreadClock, thread_named

import firmware_bridge  # noqa: F401  (registers sim://)
from firmware_bridge.codec import FrameDecoder, encode_frame
from firmware_bridge.errors import RemoteError
from firmware_bridge.protocol import Command, Status
from firmware_bridge.schemes import open_target

pytestmark = pytest.mark.timeout(30)


def test_blocking_read_honours_the_timeout_and_in_waiting(tmp_path) -> None:
    port = serial.serial_for_url(sim_url(tmp_path / "p.bin", realtime="1"), timeout=0.2)
    try:
        port.reset_input_buffer()  # the start-up log
        port.write(encode_frame(Command.HELLO, 0))
        decoder = FrameDecoder()
        deadline = time.monotonic() + 5
        frames = []
        while not frames and time.monotonic() < deadline:
            frames = [f for f in decoder.feed(port.read(1)) if f.cmd == 0x81]
        assert frames and frames[0].data[:2] == bytes([0, Status.OK])
        port.write(encode_frame(Command.STATUS_GET, 1))
        deadline = time.monotonic() + 5
        while port.in_waiting < 60 and time.monotonic() < deadline:
            time.sleep(0.001)
        waiting = port.in_waiting
        assert waiting >= 60  # a STATUS reply is 4 + 2 + 2 + 48 + 2 bytes plus SOF
        assert len(port.read(waiting)) == waiting
        port.timeout = 0.1
        port.reset_input_buffer()
        started = time.monotonic()
        assert len(port.read(100_000)) < 100_000  # cannot fill: returns at the timeout
        assert 0.09 <= time.monotonic() - started < 1.0
    finally:
        port.close()
    with pytest.raises(serial.PortNotOpenError):
        port.read(1)


def test_storage_none_refuses_to_save() -> None:
    with open_target("sim://?storage=none") as target:
        with pytest.raises(RemoteError) as info:
            target.params.save()
        assert info.value.status == Status.STORAGE_ERROR


def test_default_storage_is_a_per_user_state_file(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    with open_target("sim://") as target:
        target.params.set("core.led_blink_ms", 321)
        target.params.save()
    assert (tmp_path / "state" / "firmware-workbench" / "sim-params.bin").is_file()
    with open_target("sim://") as target:
        assert target.params.get("core.led_blink_ms") == 321


def test_speed_option_scales_virtual_time(tmp_path) -> None:
    with open_target(sim_url(tmp_path / "p.bin", speed="3")) as target:
        clock = ThreadClock(thread_named("fwsim-runner")).start()
        first = target.status.get().cycle_counter
        time.sleep(0.5)  # the measurement interval
        second = target.status.get().cycle_counter
        got = clock.stop()
    # Three times real time: never faster, and slower only by the time the simulation's
    # thread was kept waiting for a CPU (a job beside the test), as in test_end_to_end.
    cycles = second - first
    assert cycles <= 350 * got.wall_s, (cycles, got)
    assert cycles >= 250 * got.allowed_s, (cycles, got)
