"""The URL registry and the typed target interface: every scheme, its parts, and its errors.

Each scheme is opened through ``open_target`` against a real peer (the simulated robot, a
scripted firmware on TCP, a firmware on a pseudo-terminal, a GDB stub, an ELF file) and must
come back as an ``api.LinkTarget`` whose parts say what the link offers: a part a link does
not have is ``None`` and missing from ``capabilities``. Unknown schemes, bad URLs and peers
that will not open give one ``LinkError`` naming the URL, and a scheme module registered from
outside the bridge is found like ours.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
from bridge_support import sim_url
from elftools.elf.elffile import ELFFile
from fake_peers import MEMORY_BASE, PtyPeer
from gdb_stub import MemoryStub
from scripted_peer import ScriptedPeer

from firmware_bridge import humanoid, protocol, schemes
from firmware_bridge.api import LinkTarget, MemoryTarget
from firmware_bridge.elf_target import ElfTarget
from firmware_bridge.errors import LinkError, RemoteError
from firmware_bridge.gdbremote import GdbRemoteTarget
from firmware_bridge.messages import LogClient, StatusClient
from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.params import ParamClient
from firmware_bridge.protocol import Capability, Status
from firmware_bridge.schemes import open_target
from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.stream import Streamer, StreamService
from firmware_bridge.target import Target

pytestmark = pytest.mark.timeout(60)

MEMORY_ONLY_PARTS = ("params", "log", "status", "streams", "body")


class CountingPort:
    """A ``wrap_port`` wrapper: forwards everything, counts the bytes written."""

    def __init__(self, port: Any) -> None:
        self.port = port
        self.written = 0

    def write(self, data: bytes) -> int:
        self.written += len(data)
        return self.port.write(data)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.port, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("port", "written"):
            object.__setattr__(self, name, value)
        else:
            setattr(self.port, name, value)


def assert_memory_only(target: LinkTarget) -> None:
    assert isinstance(target, LinkTarget) and isinstance(target, MemoryTarget)
    assert target.hello is None
    for part in MEMORY_ONLY_PARTS:
        assert getattr(target, part) is None, part
    for flag in (Capability.PARAMETERS, Capability.LOG, Capability.STATUS,
                 Capability.STREAMING, Capability.MOTION, Capability.SIMULATED_BODY):
        assert flag not in target.capabilities
    assert Capability.MEMORY in target.capabilities
    assert humanoid.motion_for(target) is None


def test_sim_offers_every_part_and_its_body(tmp_path: Path, native_file) -> None:
    native_file(SIM_LIBRARY)
    wrappers: list[CountingPort] = []

    def wrap(port: Any) -> CountingPort:
        wrappers.append(CountingPort(port))
        return wrappers[-1]

    with open_target(sim_url(tmp_path / "p.bin"), wrap_port=wrap) as target:
        assert isinstance(target, Target) and isinstance(target, LinkTarget)
        assert isinstance(target.body, SimRobot)
        assert Capability.SIMULATED_BODY in target.capabilities
        assert target.elf_path is not None and target.elf_path.name == SIM_LIBRARY
        assert isinstance(target.params, ParamClient)
        assert isinstance(target.log, LogClient)
        assert isinstance(target.status, StatusClient)
        assert isinstance(target.streams, StreamService)
        assert target.params.count() == len(target.params.list()) > 0
        assert target.status.get().cycle_counter >= 0 and target.status.last is not None
        streamer = target.streams.open()
        try:
            assert isinstance(streamer, Streamer) and streamer.limits.stream_max >= 1
        finally:
            streamer.close()
        motion = humanoid.motion_for(target)
        assert motion is not None and motion.state().active >= 0
        assert target.stats is not None and target.alive
        # Every byte the request engine sent went through the wrapper.
        assert len(wrappers) == 1 and wrappers[0].written == target.stats.tx_bytes > 0
    assert not target.alive


def test_sim_without_a_body_says_so(tmp_path: Path, native_file) -> None:
    native_file(SIM_LIBRARY)
    with open_target(sim_url(tmp_path / "p.bin", body="0")) as target:
        assert target.body is None
        assert Capability.SIMULATED_BODY not in target.capabilities
        assert target.params is not None


def test_socket_parts_follow_the_capabilities_announced() -> None:
    peer = ScriptedPeer()  # announces memory and read-many only
    try:
        with open_target(peer.url) as target:
            assert isinstance(target, Target)
            assert target.capabilities == Capability.MEMORY | Capability.READ_MANY
            for part in MEMORY_ONLY_PARTS:
                assert getattr(target, part) is None, part
            assert humanoid.motion_for(target) is None
            assert target.read_memory(0x1000, 4) == bytes([0, 1, 2, 3])
    finally:
        peer.close()


def test_serial_device_path_opens_a_firmware_on_a_uart() -> None:
    peer = PtyPeer()
    try:
        with open_target(peer.device, baudrate=115_200) as target:
            assert isinstance(target, Target) and target.url == peer.device
            assert target.hello.firmware_name == "scripted-peer"
            assert target.read_memory(MEMORY_BASE + 16, 3) == bytes([16, 17, 18])
    finally:
        peer.close()


def test_gdb_is_memory_only() -> None:
    stub = MemoryStub()
    try:
        with open_target(stub.url) as target:
            assert isinstance(target, GdbRemoteTarget)
            assert_memory_only(target)
            assert target.stats is None and target.mem_regions() is None
            target.write_memory(0x2000, b"\x01\x02")
            assert target.read_memory(0x2000, 2) == b"\x01\x02"
    finally:
        stub.close()


def test_elf_reads_initial_contents_and_refuses_read_only_writes(native_file) -> None:
    path = native_file(SIM_LIBRARY)
    with open(path, "rb") as stream:
        elf = ELFFile(stream)
        data = next(s for s in elf.iter_sections()
                    if s.name == ".data" and s["sh_size"] >= 8)
        rodata = next(s for s in elf.iter_sections() if s.name == ".rodata")
        data_address, data_bytes = data["sh_addr"], data.data()[:8]
        rodata_address = rodata["sh_addr"]
        expected_order = "little" if elf.little_endian else "big"
    with open_target(f"elf://{path}") as target:
        assert isinstance(target, ElfTarget)
        assert_memory_only(target)
        assert target.byte_order == expected_order and target.address_size == 8
        assert target.read_memory(data_address, 8) == data_bytes
        assert target.read_many([(data_address, 2), (data_address + 2, 2)]) == [
            data_bytes[:2], data_bytes[2:4]]
        target.write_memory(data_address, b"\xaa")
        assert target.read_memory(data_address, 1) == b"\xaa"  # in the copy only
        assert target.masked_write(data_address, b"\x0f", b"\x0f") == b"\xaf"
        with pytest.raises(RemoteError) as refused:
            target.write_memory(rodata_address, b"\x00")
        assert refused.value.status == Status.READ_ONLY
        with pytest.raises(RemoteError) as outside:
            target.read_memory(0, 4)
        assert outside.value.status == Status.OUT_OF_RANGE
        regions = {region.name: region for region in target.mem_regions()}
        assert regions[".data"].writable and not regions[".rodata"].writable
    with open(path, "rb") as stream:  # the file itself is untouched
        assert ELFFile(stream).get_section_by_name(".data").data()[:8] == data_bytes


@pytest.mark.parametrize(("url", "words"), [
    ("", ["empty link URL"]),
    ("bogus://somewhere", ["bogus://somewhere", "unknown scheme bogus://", "sim://", "gdb://"]),
    ("elf://", ["elf://", "needs a path"]),
    ("elf:///no/such/firmware.elf", ["elf:///no/such/firmware.elf"]),
    ("gdb://nohostport", ["gdb://nohostport", "HOST:PORT"]),
    ("gdb://127.0.0.1:1", ["gdb://127.0.0.1:1"]),
    ("socket://127.0.0.1:1", ["socket://127.0.0.1:1"]),
    ("/dev/no-such-serial-device", ["/dev/no-such-serial-device"]),
    ("sim://?speed=fast", ["sim://?speed=fast", "speed"]),
])
def test_failures_to_open_are_one_link_error_naming_the_url(url: str, words: list[str]) -> None:
    with pytest.raises(LinkError) as failed:
        open_target(url, timeout=0.2)
    for word in words:
        assert word in str(failed.value)


def test_a_scheme_registered_from_outside_is_found(tmp_path: Path) -> None:
    package = tmp_path / "outside_schemes"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "scheme_memo.py").write_text(textwrap.dedent('''
        from firmware_bridge.elf_target import ElfTarget

        opened = []

        def open(url, options):
            opened.append((url, options.timeout, options.map_path))
            return ElfTarget(url.split("://", 1)[1])
    '''))
    sys.path.insert(0, str(tmp_path))
    try:
        with pytest.raises(LinkError, match="unknown scheme memo://"):
            open_target("memo:///x")
        schemes.register_package("outside_schemes")
        assert "memo" in schemes.known_schemes()
        assert schemes.scheme_of("MEMO:///x") == "memo" and schemes.scheme_of("COM3") == "serial"
        elf = Path(protocol.__file__)  # not an ELF: the outside scheme's own error comes back
        with pytest.raises(LinkError, match=f"memo://{elf}"):
            open_target(f"memo://{elf}", timeout=3.0, map_path="m.map")
        module = schemes.find_scheme("memo")
        assert module is not None and module.opened == [(f"memo://{elf}", 3.0, Path("m.map"))]
    finally:
        schemes.unregister_package("outside_schemes")
        sys.path.remove(str(tmp_path))
        sys.modules.pop("outside_schemes.scheme_memo", None)
        sys.modules.pop("outside_schemes", None)
    assert "outside_schemes" not in schemes.SCHEME_PACKAGES


def test_humanoid_codecs_left_the_generic_protocol() -> None:
    assert "MotionCommand" not in vars(protocol) and "encode_walk" not in vars(protocol)
    assert not hasattr(protocol, "MotionCommand") and not hasattr(protocol, "ParamInfo")
    assert humanoid.encode_walk(0.1, 0.0, -0.2) == b"\x64\x00\x00\x00\x38\xff"
