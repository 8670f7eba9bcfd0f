"""The x86-64 C++ zoo as a running process under ``gdbserver``, read through ``gdb://``.

Each host build of the zoo is started by ``gdbserver`` on a free loopback port. gdb attaches
first (``target remote``), lets the program run its initialisation, which changes some of its
state and then stops the process with ``SIGSTOP``, answers the oracle's questions about that
live state and disconnects, leaving the process stopped. The workbench then attaches through
``gdb://127.0.0.1:PORT`` (its continue lets the program block on its standard input, where it
sits still), reads every leaf and must find gdb's values at gdb's run-time addresses: the
programs are PIE, so this needs the load bias the workbench reads from the server's auxiliary
vector. Deadlines follow progress: each request has its own timeout, never the whole run.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from cpp_builds import CPP_BUILD_NAMES, get_cpp_build
from gdb_query import ask
from test_cpp_zoo import gdb_query
from test_gdb_oracle import run_vars
from wait_support import wait_for

from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.program import Program

HOST_BUILDS = [name for name in CPP_BUILD_NAMES if "-x86_64-" in name]
REQUEST_TIMEOUT_S = 30.0  # per packet: a loaded machine is slow, a stuck server is stuck
_LISTENING = re.compile(r"Listening on port (\d+)")
_CREATED = re.compile(r"pid = (\d+)")


class Served:
    """A program started under ``gdbserver``: its port, its pid, what the server said."""

    def __init__(self, elf: Path) -> None:
        self.elf = elf
        self.server = subprocess.Popen(
            ["gdbserver", "127.0.0.1:0", str(elf)], stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        found = wait_for(lambda: self._match(_LISTENING) or self.server.poll() is not None,
                         "gdbserver to listen", deadline_s=120)
        if found is True:
            raise AssertionError(f"gdbserver ended: {''.join(self.lines)}")
        self.port = int(found)
        self.pid = int(self._match(_CREATED) or 0)

    def _read(self) -> None:
        assert self.server.stderr is not None
        for line in self.server.stderr:
            self.lines.append(line)

    def _match(self, pattern: re.Pattern[str]) -> str | None:
        for line in list(self.lines):
            if match := pattern.search(line):
                return match.group(1)
        return None

    def close(self) -> None:
        """Let the program end (its input closes), then make sure both processes are gone."""
        assert self.server.stdin is not None
        with contextlib.suppress(OSError):
            self.server.stdin.close()
        try:
            # After the workbench's detach the server ends by itself; if a failure came first
            # it still holds the program and waits for another debugger: stopped below.
            self.server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.server.kill()
            self.server.wait()
        self._reader.join(timeout=30)  # the pipe's end: the server and the program are gone
        assert self.server.stderr is not None
        self.server.stderr.close()
        if self.pid:
            # Detached from the server, the program ends on its closed input; one still there
            # (the server was killed holding it, stopped) is ours to end, and only that one.
            with contextlib.suppress(AssertionError):
                wait_for(lambda: not self._program_alive(), "the program to end", deadline_s=30)
            if self._program_alive():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(self.pid, signal.SIGKILL)

    def _program_alive(self) -> bool:
        """Whether our program still runs under its pid (not ended, not a zombie, not reused)."""
        try:
            state = Path(f"/proc/{self.pid}/stat").read_text().rpartition(")")[2].split()[0]
            running = Path(f"/proc/{self.pid}/exe").resolve() == self.elf.resolve()
        except OSError:
            return False
        return state != "Z" and running


@contextlib.contextmanager
def served(elf: Path) -> Iterator[Served]:
    program = Served(elf)
    try:
        yield program
    finally:
        program.close()


@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", HOST_BUILDS)
def test_live_cpp_values_agree_with_gdb(name: str, build_dir: Path, capsys,
                                        tmp_path: Path) -> None:
    build: Any = get_cpp_build(name, build_dir)
    leaves = run_vars(capsys, str(build.elf), "--json", "--flat", "--no-cache")
    names = [r["name"] for r in run_vars(capsys, str(build.elf), "--json", "--no-cache")]
    leaves = [leaf for leaf in leaves if not leaf["path"].startswith("__")]  # runtime's own
    program = Program.load(build.elf, use_cache=False)
    with served(build.elf) as live:
        answers = ask(build, gdb_query(leaves, names), tmp_path,
                      before=[f"target remote 127.0.0.1:{live.port}", "continue"],
                      after=["disconnect"])
        url = f"gdb://127.0.0.1:{live.port}"
        with open_target(url, elf=build.elf, timeout=REQUEST_TIMEOUT_S) as target:
            session = Session(program, target)
            assert session.bias != 0  # a PIE process: relocated by the loader
            wrong = []
            compared = 0
            for leaf, gdb in zip(leaves, answers, strict=True):
                if leaf["address"] is None or "address" not in gdb:
                    continue  # no storage (dropped, folded away): the image test covers it
                node = session.resolve(leaf["path"])
                if session.runtime_address(node) != gdb["address"]:
                    wrong.append((leaf["path"], hex(session.runtime_address(node)),
                                  hex(gdb["address"])))
                    continue
                if gdb.get("value") is None:
                    continue  # a reference, or an aggregate gdb gives no scalar for
                value = session.read_node(node)
                if isinstance(gdb["value"], str):
                    value = session.format(leaf["path"], value)
                if value != gdb["value"]:
                    wrong.append((leaf["path"], value, gdb["value"]))
                compared += 1
            assert not wrong, wrong[:10]
            assert compared > 40
            # The state the program made at run time, not the image's: use_zoo(1) ran.
            assert session.read("g_multi.multi_m") == 1
            vptr = next(leaf["path"] for leaf in leaves if leaf["path"].startswith(
                "g_square._vptr"))  # g++ spells it _vptr.Shape, clang++ _vptr$Shape
            assert session.read(vptr) != 0  # relocated at load time


def test_the_load_bias_from_an_auxiliary_vector(build_dir: Path) -> None:
    """``AT_ENTRY`` minus the ELF's entry, in the server's word size and byte order, read in
    ``qXfer`` chunks; a server that announces no auxiliary vector runs the image unrelocated."""
    from firmware_bridge import gdb_offsets

    elf = get_cpp_build("g++-sh-be-dwarf4-O1", build_dir).elf  # 32-bit, big-endian
    entry = gdb_offsets.elf_entry(elf)
    words = [3, 0x1000, 9, entry + 0x4000, 0, 0]  # AT_PHDR, AT_ENTRY, AT_NULL
    auxv = b"".join(w.to_bytes(4, "big") for w in words)

    class Server:
        url, byte_order, address_size = "gdb://test", "big", 4

        def __init__(self) -> None:
            self.features = {gdb_offsets.AUXV_FEATURE}
            self.asked: list[bytes] = []

        def query(self, request: bytes) -> bytes:
            self.asked.append(request)
            start = int(request.rsplit(b":", 1)[1].split(b",")[0], 16)
            part = auxv[start : start + 8]  # a stub with small packets: 8 bytes a reply
            return (b"l" if start + 8 >= len(auxv) else b"m") + part

    server = Server()
    assert gdb_offsets.load_bias(server, elf) == 0x4000
    assert len(server.asked) == 3
    server.features = set()
    assert gdb_offsets.load_bias(server, elf) == 0
