"""The Target's request machinery against a scripted peer over a real TCP socket: matching
of concurrent and out-of-order replies, retries after a lost reply, immediate resend on
FRAME_ERROR, timeouts, error replies and a peer that hangs up."""

from __future__ import annotations

import threading
import time

import pytest
from scripted_peer import ScriptedPeer

from firmware_bridge.errors import LinkError, RemoteError, RequestTimeout
from firmware_bridge.protocol import Command, Status
from firmware_bridge.schemes import open_target

pytestmark = pytest.mark.timeout(30)


def test_handshake_and_read() -> None:
    peer = ScriptedPeer()
    with open_target(peer.url) as target:
        assert target.hello.firmware_name == "scripted-peer"
        assert target.hello.build_id == b"\xbe\xef"
        assert target.read_memory(0x1010, 4) == bytes([0x10, 0x11, 0x12, 0x13])
        # longer than one reply can carry: split into a pipeline of requests
        assert target.read_memory(0x1000, 1000) == bytes(peer.memory[:1000])
        stats = target.stats
        assert stats.tx_frames == stats.rx_frames == 2 + 4
        assert stats.last_rtt_s is not None and stats.last_rtt_s > 0
    peer.close()


def test_concurrent_requests_with_replies_out_of_order() -> None:
    # Even-numbered reads are answered late, so replies overtake each other.
    def script(cmd: int, nth: int) -> str:
        return "delay:0.2" if cmd == Command.READ_MEM and nth % 2 == 0 else "answer"

    peer = ScriptedPeer(script)
    results: dict[int, bytes] = {}
    with open_target(peer.url, timeout=2.0) as target:

        def reader(address: int) -> None:
            results[address] = target.read_memory(address, 8)

        threads = [threading.Thread(target=reader, args=(0x1000 + 8 * i,)) for i in range(10)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(10)
        assert target.stats.retries == 0
    for i in range(10):
        assert results[0x1000 + 8 * i] == bytes(range(8 * i, 8 * i + 8))
    peer.close()


def test_lost_reply_is_retried_after_timeout() -> None:
    peer = ScriptedPeer(
        lambda cmd, nth: "ignore" if cmd == Command.READ_MEM and nth == 0 else "answer"
    )
    with open_target(peer.url, timeout=0.2, retries=2) as target:
        started = time.monotonic()
        assert target.read_memory(0x1004, 2) == bytes([4, 5])
        assert time.monotonic() - started >= 0.2
        assert target.stats.retries == 1
    reads = [seq for cmd, seq in peer.received if cmd == Command.READ_MEM]
    assert len(reads) == 2 and reads[0] != reads[1]  # the retry is a new frame with a new SEQ
    peer.close()


def test_frame_error_triggers_resend_at_once() -> None:
    peer = ScriptedPeer(
        lambda cmd, nth: "frame_error" if cmd == Command.READ_MEM and nth == 0 else "answer"
    )
    with open_target(peer.url, timeout=5.0) as target:
        started = time.monotonic()
        assert target.read_memory(0x1000, 1) == b"\x00"
        assert time.monotonic() - started < 1.0  # far less than the 5 s timeout
        assert target.stats.frame_errors == 1
        assert target.stats.retries == 1
    peer.close()


def test_seq_gaps_count_as_lost_frames() -> None:
    peer = ScriptedPeer(
        lambda cmd, nth: "gap:3" if cmd == Command.READ_MEM and nth == 1 else "answer"
    )
    with open_target(peer.url) as target:
        for _ in range(3):
            target.read_memory(0x1000, 1)
        assert target.stats.lost_frames == 3
    peer.close()


def test_no_reply_ends_in_request_timeout() -> None:
    peer = ScriptedPeer(lambda cmd, nth: "ignore" if cmd == Command.READ_MEM else "answer")
    with open_target(peer.url, timeout=0.1, retries=2) as target:
        started = time.monotonic()
        with pytest.raises(RequestTimeout, match="READ_MEM"):
            target.read_memory(0x1000, 1)
        assert 0.3 <= time.monotonic() - started < 2.0
        assert target.stats.timeouts == 1
    assert sum(1 for cmd, _ in peer.received if cmd == Command.READ_MEM) == 3
    peer.close()


def test_error_reply_raises_remote_error() -> None:
    peer = ScriptedPeer()
    with open_target(peer.url) as target:
        with pytest.raises(RemoteError) as info:
            target.read_memory(0x3000, 4)
        assert info.value.status == Status.OUT_OF_RANGE
        with pytest.raises(RemoteError) as info:
            target.request(0x07)
        assert info.value.status == Status.UNKNOWN_COMMAND
        # the link is still fine afterwards
        assert target.read_memory(0x1001, 1) == b"\x01"
    peer.close()


def test_peer_hanging_up_fails_the_waiting_request_promptly() -> None:
    peer = ScriptedPeer(lambda cmd, nth: "close" if cmd == Command.READ_MEM else "answer")
    with open_target(peer.url, timeout=10.0) as target:
        started = time.monotonic()
        with pytest.raises(LinkError) as info:
            target.read_memory(0x1000, 1)
        assert not isinstance(info.value, RequestTimeout)
        assert time.monotonic() - started < 2.0
        assert not target.alive
        with pytest.raises(LinkError):
            target.read_memory(0x1000, 1)


def test_silent_peer_fails_the_handshake_with_a_clear_error() -> None:
    peer = ScriptedPeer(lambda cmd, nth: "ignore")
    with pytest.raises(LinkError, match="no answer to HELLO"):
        open_target(peer.url, timeout=0.1, retries=1)
    peer.close()


@pytest.mark.parametrize(
    "url,match",
    [
        ("nosuch://x", "cannot open nosuch://x"),
        ("socket://127.0.0.1:1", "cannot open socket://127.0.0.1:1"),
        ("/dev/does-not-exist", "cannot open /dev/does-not-exist"),
        ("", "empty link URL"),
    ],
)
def test_unreachable_urls_raise_link_error(url: str, match: str) -> None:
    with pytest.raises(LinkError, match=match):
        open_target(url, timeout=0.2)
