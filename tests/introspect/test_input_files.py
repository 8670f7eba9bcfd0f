"""Inputs that are not regular files, or not whole ones, give one clear line and never hang.

A FIFO as ELF or map file, ``/dev/zero``, a directory, an oversized or half-truncated map file,
a damaged build-id note and a compressed section whose header lies, each through
``Program.load`` and through ``workbench vars`` as a user runs it. Nothing here can hang or
exhaust the machine if a check is missing: the FIFO load runs in a thread (freed by opening the
FIFO's write end) or a subprocess, both with a deadline of a multiple of the measured time of
the same load on a regular file, and every subprocess runs under an address-space limit, so
that reading ``/dev/zero`` ends in a ``MemoryError``.
"""

from __future__ import annotations

import os
import resource
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from fixture_builds import Build, get_build

from workbench.introspect.elf_file import ElfFile
from workbench.introspect.input_files import MAX_MAP_FILE_BYTES
from workbench.introspect.program import IntrospectError, Program

REPO = Path(__file__).resolve().parents[2]
BUILD = "x86_64-dwarf5-O2"
# A refusal is far cheaper than a load; 20 loads' time is a deadline no working check misses.
DEADLINE_FACTOR = 20
ADDRESS_SPACE_LIMIT = 3 << 30  # bytes: room for the interpreter, not for /dev/zero


@pytest.fixture(scope="module")
def image(build_dir: Path) -> Build:
    return get_build(BUILD, build_dir)


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_LIMIT, ADDRESS_SPACE_LIMIT))


def vars_cli(*args: str | Path, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "workbench.cli", "vars", "--no-cache", *map(str, args)],
        cwd=REPO, capture_output=True, text=True, timeout=timeout, preexec_fn=_limit_memory,
    )


def load_in_child(elf: str | Path, map_path: str | Path | None,
                  timeout: float) -> subprocess.CompletedProcess[str]:
    """``Program.load`` in a child: prints its warnings, or the ``IntrospectError`` line."""
    script = (
        "import sys\n"
        "from workbench.introspect.program import IntrospectError, Program\n"
        "try:\n"
        "    p = Program.load(sys.argv[1], map_path=sys.argv[2] or None, use_cache=False)\n"
        "except IntrospectError as exc:\n"
        "    print('error:', exc)\n"
        "else:\n"
        "    print('\\n'.join(['loaded', *p.warnings]))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", script, str(elf), str(map_path or "")], cwd=REPO,
        capture_output=True, text=True, timeout=timeout, preexec_fn=_limit_memory,
    )


@pytest.fixture(scope="module")
def cli_deadline(image: Build) -> float:
    """``DEADLINE_FACTOR`` times what listing the regular ELF and map takes, measured now."""
    start = time.monotonic()
    done = vars_cli(image.elf, "--map", image.map, timeout=600)
    elapsed = time.monotonic() - start
    assert done.returncode == 0, done.stderr
    return DEADLINE_FACTOR * elapsed


def one_clear_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    return lines[0]


def test_a_fifo_as_elf_or_map_is_refused_by_program_load(image: Build, tmp_path: Path) -> None:
    # The baseline goes through the same thread start and join as the loads measured against it.
    start = time.monotonic()
    baseline = threading.Thread(
        target=Program.load, args=(image.elf,), kwargs={"map_path": image.map, "use_cache": False})
    baseline.start()
    baseline.join()
    deadline = DEADLINE_FACTOR * (time.monotonic() - start)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for elf, map_path in ((fifo, None), (image.elf, fifo)):
        outcome: list[object] = []

        def load(elf: Path = elf, map_path: Path | None = map_path,
                 outcome: list[object] = outcome) -> None:
            try:
                outcome.append(Program.load(elf, map_path=map_path, use_cache=False))
            except IntrospectError as exc:
                outcome.append(exc)

        worker = threading.Thread(target=load, daemon=True)
        worker.start()
        worker.join(deadline)
        hung = worker.is_alive()
        if hung:  # free the reader blocked in open(): a writer that says nothing at once
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
            worker.join(deadline)
        assert not hung, f"Program.load({elf}, {map_path}) still blocked after {deadline:.1f} s"
        (result,) = outcome
        if map_path is None:
            assert isinstance(result, IntrospectError)
            assert str(result) == (f"cannot read {fifo}: it is a FIFO (named pipe), "
                                   "not a regular file")
        else:
            assert isinstance(result, Program)
            assert result.map_path is None
            assert result.warnings == [f"map file ignored: cannot read map file {fifo}: it is a "
                                       "FIFO (named pipe), not a regular file"]


def test_a_fifo_as_elf_or_map_is_refused_by_vars(image: Build, tmp_path: Path,
                                                  cli_deadline: float) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    try:
        as_elf = vars_cli(fifo, timeout=cli_deadline)
        as_map = vars_cli(image.elf, "--map", fifo, timeout=cli_deadline)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"workbench vars hung on a FIFO: {exc}")
    assert as_elf.returncode == 1
    assert "FIFO (named pipe), not a regular file" in one_clear_line(as_elf.stderr)
    assert str(fifo) in as_elf.stderr
    assert as_map.returncode == 0 and "g_robot" in as_map.stdout
    assert "map file ignored" in one_clear_line(as_map.stderr)
    assert "FIFO" in as_map.stderr


def test_devices_and_directories_are_refused(image: Build, tmp_path: Path,
                                            cli_deadline: float) -> None:
    for elf, map_path, expected in (
        ("/dev/zero", None, "error: cannot read /dev/zero: it is a character device"),
        (tmp_path, None, f"error: cannot read {tmp_path}: it is a directory"),
        (image.elf, "/dev/zero", "map file /dev/zero: it is a character device"),
    ):
        child = load_in_child(elf, map_path, cli_deadline)
        assert "Traceback" not in child.stderr and child.returncode == 0, child.stderr
        assert expected in child.stdout
        args = [elf] if map_path is None else [elf, "--map", map_path]
        done = vars_cli(*args, timeout=cli_deadline)
        assert done.returncode == (1 if map_path is None else 0)
        assert expected.removeprefix("error: ") in one_clear_line(done.stderr)


def test_an_oversized_map_file_is_refused(image: Build, tmp_path: Path,
                                          cli_deadline: float) -> None:
    huge = tmp_path / "huge.map"
    with open(huge, "wb") as handle:  # sparse: costs no disk, but a reader would read it all
        handle.write(b"Memory Configuration\n\nLinker script and memory map\n")
        handle.truncate(MAX_MAP_FILE_BYTES + (1 << 20))
    program = Program.load(image.elf, map_path=huge, use_cache=False)
    assert program.map_path is None
    (warning,) = program.warnings
    assert warning.startswith(f"map file ignored: map file {huge} is 257.0 MiB, more than")
    done = vars_cli(image.elf, "--map", huge, timeout=cli_deadline)
    assert done.returncode == 0
    assert "257.0 MiB, more than the 256 MiB" in one_clear_line(done.stderr)


def test_a_half_truncated_map_file_warns(image: Build, tmp_path: Path,
                                         cli_deadline: float) -> None:
    text = image.map.read_text()
    assert Program.load(image.elf, map_path=image.map, use_cache=False).warnings == []
    half = tmp_path / "half.map"
    half.write_text(text[: len(text) // 2])
    program = Program.load(image.elf, map_path=half, use_cache=False)
    assert program.map_path == half  # what was read is still used
    (warning,) = program.warnings
    assert warning == (f"map file: {half} looks truncated (it does not end as a GNU ld map file "
                       "does); regions and objects past the cut are unknown")
    done = vars_cli(image.elf, "--map", half, timeout=cli_deadline)
    assert done.returncode == 0 and "g_robot" in done.stdout
    assert "looks truncated" in one_clear_line(done.stderr)


def _damaged_build_ids(elf: Path, tmp_path: Path) -> list[Path]:
    data = elf.read_bytes()
    parsed = ElfFile(data)
    note = parsed.section_by_name(".note.gnu.build-id")
    assert note is not None and parsed.build_id()
    order = "<" if parsed.little_endian else ">"
    victims = []
    for i, (where, patch) in enumerate((
        (0, struct.pack(order + "I", 0xFFFFFFF0)),  # namesz past the section
        (4, struct.pack(order + "I", 0xFFFFFFF0)),  # descsz past the section
        (4, struct.pack(order + "I", 0)),  # an empty build id
        (12, b"\xff\xfe\x00\x00"),  # not "GNU"
        (16, b""),  # cut: the section header's size stays, the bytes become another's
    )):
        damaged = bytearray(data)
        start = note.offset + where
        if patch:
            damaged[start : start + len(patch)] = patch
        else:
            damaged[start : note.offset + note.size] = bytes(note.offset + note.size - start)
        victim = tmp_path / f"build-id-{i}.elf"
        victim.write_bytes(bytes(damaged))
        victims.append(victim)
    return victims


def test_a_damaged_build_id_note_is_no_crash(image: Build, tmp_path: Path,
                                             cli_deadline: float) -> None:
    for victim in _damaged_build_ids(image.elf, tmp_path):
        try:
            program = Program.load(victim, use_cache=False)
        except IntrospectError as exc:
            assert str(victim) in str(exc)
        else:
            assert isinstance(program.build_id, bytes)
            assert "g_robot" in program.by_name
        done = vars_cli(victim, timeout=cli_deadline)
        assert "Traceback" not in done.stderr, done.stderr
        assert done.returncode == 0 or str(victim) in one_clear_line(done.stderr)


def _compressed_with_claim(elf: Path, tmp_path: Path, claim: int | None) -> Path:
    """``elf`` with zlib-compressed debug sections; ``claim`` replaces the inflated size in
    the compression header of ``.debug_info`` (None: left as objcopy wrote it)."""
    compressed = tmp_path / f"compressed-{claim}.elf"
    subprocess.run(["objcopy", "--compress-debug-sections=zlib", str(elf), str(compressed)],
                   check=True)
    if claim is not None:
        data = bytearray(compressed.read_bytes())
        parsed = ElfFile(bytes(data))
        info = parsed.section_by_name(".debug_info")
        assert info is not None and info.flags & 0x800  # SHF_COMPRESSED
        order = "<" if parsed.little_endian else ">"
        if parsed.elfclass == 64:
            struct.pack_into(order + "Q", data, info.offset + 8, claim)
        else:
            struct.pack_into(order + "I", data, info.offset + 4, claim)
        compressed.write_bytes(bytes(data))
    return compressed


def test_a_compressed_section_inflates_only_to_what_its_header_says(
    image: Build, tmp_path: Path, cli_deadline: float
) -> None:
    honest = _compressed_with_claim(image.elf, tmp_path, None)
    assert "g_robot" in Program.load(honest, use_cache=False).by_name
    for claim, expected in ((64, "inflates to more bytes than its header's 64"),
                            (1 << 40, "claims to inflate to 1,099,511,627,776 bytes")):
        victim = _compressed_with_claim(image.elf, tmp_path, claim)
        with pytest.raises(IntrospectError, match=expected) as caught:
            Program.load(victim, use_cache=False)
        assert str(victim) in str(caught.value)
        done = vars_cli(victim, timeout=cli_deadline)
        assert done.returncode == 1
        line = one_clear_line(done.stderr)
        assert expected in line and str(victim) in line
