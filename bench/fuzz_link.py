"""Reliability suite: corrupted frames, mutated ELF and map files, kill-and-restart under capture.

Four parts, each reported as tried / clean error / crash / hang / wrong:

* ``bench/fuzz_frames.py``: corrupted frames over TCP into the POSIX firmware (the ASan build
  with ``--asan-build DIR``, e.g. one configured with ``-fsanitize=address`` into ``build-asan``);
* ``bench/fuzz_files.py``: mutated ELF and map files through the ``Program`` loader in-process
  and a few through ``workbench vars`` as a subprocess;
* ``bench/fuzz_restart.py``: the firmware killed and restarted under ``workbench capture``,
  which must notice each loss, reconnect and exit non-zero with the gaps marked;
* ``bench/fuzz_relink.py``: the same under the window's link (the headless ``Connection``),
  whose plots and watch must resume after each reconnect, within a bound derived from the
  run's own reconnect times, leaving no thread or file descriptor behind.

Run: ``PYTHONPATH=. .venv/bin/python bench/fuzz_link.py [--quick] [--asan-build DIR]``
(``FIRMWARE_BRIDGE_NATIVE`` as for the tests). The full run sends 100,000 frames, 1,000 mutated
files and 100 kill-restarts under each of a capture and the link; ``--quick`` a few percent
of that. Exit status 1 when any part has a crash, a hang or a wrong result; the inputs that
caused them are printed, and the link's reconnect figures.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from fuzz_files import fuzz_files  # noqa: E402
from fuzz_frames import Tally, fuzz_frames  # noqa: E402
from fuzz_relink import kill_restart_link  # noqa: E402
from fuzz_restart import kill_restart  # noqa: E402

from firmware_bridge.native import POSIX_EXECUTABLE, native_path  # noqa: E402

START_DEADLINE_S = 10.0
FULL = {"frames": 100_000, "files": 1_000, "cli_files": 30, "restarts": 100}
QUICK = {"frames": 5_000, "files": 100, "cli_files": 5, "restarts": 5}


@dataclass
class Firmware:
    """One ``humanoid_posix`` started here; ``url`` is ``socket://HOST:PORT``."""

    process: subprocess.Popen[bytes]
    url: str

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(timeout=5)


class Starter:
    """Starts the firmware (``listen``: a given address, to come back where it was)."""

    def __init__(self, executable: Path, workdir: Path) -> None:
        self.executable = executable
        self.workdir = workdir
        self.started: list[Firmware] = []

    def __call__(self, listen: str = "127.0.0.1:0") -> Firmware:
        log = self.workdir / f"fw-{len(self.started)}"
        log.mkdir()
        with open(log / "stdout", "wb") as out, open(log / "stderr", "wb") as err:
            process = subprocess.Popen(
                [str(self.executable), "--listen", listen, "--storage",
                 str(self.workdir / "params.bin")], stdout=out, stderr=err)
        deadline = time.monotonic() + START_DEADLINE_S
        while "\n" not in (text := (log / "stdout").read_text(errors="replace")):
            if process.poll() is not None or time.monotonic() > deadline:
                process.kill()
                raise RuntimeError(f"{self.executable} did not start: "
                                   f"{(log / 'stderr').read_text(errors='replace')}")
            time.sleep(0.01)
        firmware = Firmware(process, f"socket://{text.split()[2]}")
        self.started.append(firmware)
        return firmware

    def stop_all(self) -> None:
        for firmware in self.started:
            firmware.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (about a minute)")
    parser.add_argument("--asan-build", type=Path,
                        help="a firmware build directory whose native/humanoid_posix to fuzz")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--only", choices=("frames", "files", "restarts", "relinks"),
                        action="append")
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else FULL
    elf = native_path(POSIX_EXECUTABLE)
    map_path = elf.with_name(elf.name + ".map")
    fuzzed = (args.asan_build / "native" / POSIX_EXECUTABLE) if args.asan_build else elf
    parts = args.only or ["frames", "files", "restarts", "relinks"]
    figures = None
    tallies: list[Tally] = []
    with tempfile.TemporaryDirectory(prefix="fuzz-link-") as tmp:
        work = Path(tmp)
        frames_dir, restart_dir, files_dir = work / "frames", work / "restarts", work / "files"
        relink_dir = work / "relinks"
        for d in (frames_dir, restart_dir, files_dir, relink_dir):
            d.mkdir()
        try:
            if "frames" in parts:
                starter = Starter(fuzzed, frames_dir)
                print(f"frames: {sizes['frames']} into {fuzzed}", flush=True)
                tallies.append(fuzz_frames(starter, sizes["frames"], seed=args.seed))
                starter.stop_all()
            if "files" in parts:
                print(f"files: {sizes['files']} mutants of {elf.name} and its map", flush=True)
                tallies.extend(fuzz_files(elf, map_path, sizes["files"], files_dir,
                                          seed=args.seed, cli_count=sizes["cli_files"]))
            if "restarts" in parts:
                starter = Starter(elf, restart_dir)
                print(f"restarts: {sizes['restarts']} kills under capture", flush=True)
                tallies.append(kill_restart(starter, elf, sizes["restarts"], restart_dir))
                starter.stop_all()
            if "relinks" in parts:
                starter = Starter(elf, relink_dir)
                print(f"relinks: {sizes['restarts']} kills under the window's link", flush=True)
                tally, figures = kill_restart_link(starter, elf, map_path, sizes["restarts"])
                tallies.append(tally)
                starter.stop_all()
        except KeyboardInterrupt:
            return 130
    print()
    for tally in tallies:
        print(tally.line())
        for example in tally.examples:
            print(f"    {example[:2000]}")
    if figures is not None:
        print(figures.line())
    return 0 if all(t.ok for t in tallies) else 1


if __name__ == "__main__":
    sys.exit(main())
