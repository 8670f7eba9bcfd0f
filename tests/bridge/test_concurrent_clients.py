"""One client at a time, said plainly: a second TCP client, an idle connection, a shared port.

The POSIX firmware serves one TCP client; a second one must hear at once that the firmware is
busy (not wait for HELLO to time out), a connection that never sends a valid frame must not
keep the slot for good, and a serial device is opened exclusively so two programs cannot
split its bytes.
"""

from __future__ import annotations

import socket
import time

import pytest
from fake_peers import PtyPeer

from firmware_bridge.errors import LinkError, TargetBusy
from firmware_bridge.schemes import open_target
from workbench.cli import main

pytestmark = pytest.mark.timeout(60)

# Far below the 3 tries of 1 s a HELLO waits before "no answer to HELLO" (the old behaviour):
# the refusal is one frame sent on accept.
BUSY_WITHIN_S = 1.5


def _host_port(url: str) -> tuple[str, int]:
    host, port = url.removeprefix("socket://").rsplit(":", 1)
    return host, int(port)


def test_a_second_client_is_told_busy_at_once(posix_firmware, capsys) -> None:
    firmware = posix_firmware("tcp")
    with open_target(firmware.url) as first:
        started = time.monotonic()
        code = main(["info", firmware.url])
        elapsed = time.monotonic() - started
        _, err = capsys.readouterr()
        assert code != 0
        assert "busy: another client is attached" in err, err
        assert len(err.strip().splitlines()) == 1, err
        assert elapsed < BUSY_WITHIN_S + 1.0, elapsed  # info's own start-up on top
        # The first client is untouched by the refusal.
        assert first.alive
        assert first.read_memory(first.hello.anchor_address, 4)


def test_the_refusal_is_a_target_busy_error(posix_firmware) -> None:
    firmware = posix_firmware("tcp")
    with open_target(firmware.url):
        started = time.monotonic()
        with pytest.raises(TargetBusy, match="busy: another client is attached"):
            open_target(firmware.url)
        assert time.monotonic() - started < BUSY_WITHIN_S
    # Once the first leaves, the next one attaches.
    with open_target(firmware.url) as again:
        assert again.hello.protocol_version == 1


def test_an_idle_raw_connection_is_dropped_and_a_client_then_attaches(posix_firmware) -> None:
    firmware = posix_firmware("tcp")
    idle = socket.create_connection(_host_port(firmware.url))
    try:
        idle.settimeout(15.0)  # the firmware drops it after 3 s; far more means it never does
        started = time.monotonic()
        while idle.recv(4096):  # what the firmware sends an attached client (STATUS, LOG)
            pass  # a recv timeout (the connection never dropped) raises and fails the test
        assert time.monotonic() - started < 10.0
    finally:
        idle.close()
    with open_target(firmware.url) as client:
        assert client.alive
        assert client.hello.firmware_name == "humanoid-core"


def test_a_client_that_said_hello_is_not_dropped_when_idle(posix_firmware) -> None:
    firmware = posix_firmware("tcp")
    with open_target(firmware.url) as client:
        status = client.status
        assert status is not None
        # Periodic STATUS keeps arriving well past the first-frame deadline of 3 s.
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline:
            assert client.alive
            time.sleep(0.2)
        assert client.read_memory(client.hello.anchor_address, 4)


def test_a_serial_device_is_opened_exclusively() -> None:
    peer = PtyPeer()
    try:
        with open_target(peer.device) as first:
            with pytest.raises(LinkError, match="another program has the port open"):
                open_target(peer.device)
            assert first.read_memory(0x1000, 4) == bytes([0, 1, 2, 3])
        with open_target(peer.device) as again:  # the lock goes with the first's close
            assert again.alive
    finally:
        peer.close()
