"""The reliability suite in short (``bench/fuzz_link.py`` runs it in full): zero crashes, hangs
and wrong results from corrupted frames over TCP, mutated ELF and map files, and kill-restarts
of the firmware under ``workbench capture`` and under the window's link (the headless
``Connection``: plots and watch resume, no thread or file descriptor left over).

The frames go to the POSIX firmware the ``posix_firmware`` fixture starts (the plain build; the
bench takes the ASan one); the files are mutants of a small fixture build of the introspection
tests, loaded in-process and two through ``workbench vars``. Files that are not regular files
(a FIFO, ``/dev/zero``) are left to the full run while issue 17 item 5 is open.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "bench"))
sys.path.insert(0, str(REPO / "tests" / "introspect"))

from fixture_builds import get_build  # noqa: E402
from fuzz_files import fuzz_files  # noqa: E402
from fuzz_frames import Tally, fuzz_frames  # noqa: E402
from fuzz_relink import kill_restart_link  # noqa: E402
from fuzz_restart import kill_restart  # noqa: E402


def _assert_clean(tally: Tally, tried: int) -> None:
    assert tally.tried >= tried, tally.line()
    assert tally.ok, tally.line() + "\n" + "\n".join(tally.examples)
    assert tally.clean == tally.tried


@pytest.mark.timeout(120)
def test_corrupted_frames_are_refused_and_the_firmware_serves_on(posix_firmware) -> None:
    tally = fuzz_frames(lambda: posix_firmware("tcp"), 2_000, seed=17)
    _assert_clean(tally, 2_000)


@pytest.mark.timeout(240)
def test_mutated_elf_and_map_files_end_in_a_listing_or_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "build").mkdir()
    build = get_build("x86_64-dwarf5-O0", tmp_path / "build")
    work = tmp_path / "mutants"
    work.mkdir()
    loader, cli = fuzz_files(build.elf, build.map, 50, work, seed=17, cli_count=2,
                             special=False)
    _assert_clean(loader, 50)
    _assert_clean(cli, 2)


@pytest.mark.timeout(120)
def test_a_capture_notices_each_kill_and_reconnects(
    posix_firmware, native_file: Callable[[str], Path], tmp_path: Path
) -> None:
    def start(listen: str = "127.0.0.1:0") -> object:
        return posix_firmware("tcp", listen=listen)

    tally = kill_restart(start, native_file(POSIX_EXECUTABLE), 3, tmp_path, per_capture=3)
    _assert_clean(tally, 3)


@pytest.mark.timeout(180)
def test_the_windows_link_comes_back_after_each_kill_with_plots_and_watch(
    posix_firmware, native_file: Callable[[str], Path]
) -> None:
    def start(listen: str = "127.0.0.1:0") -> object:
        return posix_firmware("tcp", listen=listen)

    tally, figures = kill_restart_link(start, native_file(POSIX_EXECUTABLE),
                                       native_file(POSIX_MAP), 4)
    _assert_clean(tally, 4)
    assert len(figures.reconnect_s) == 4, figures.line()
    assert max(figures.reconnect_s) <= figures.bound_s, figures.line()
    assert figures.threads[1] <= figures.threads[0] and figures.fds[1] <= figures.fds[0]
