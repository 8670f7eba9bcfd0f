"""RAM and flash the firmware agent costs on a Cortex-M3 at -Os, and its time per cycle.

Builds the minimal example (firmware/examples/minimal) with its own CMake cross build at
MinSizeRel (-Os, soft float), once with the agent's default sizes (fw_config.h) and once with
a small configuration given on the command line, and prints for each: the agent's objects
(``arm-none-eabi-size`` on libfw_agent.a), and what the linked image holds from the agent,
the C library, the board library and the example, taken from the GNU ld map (flash = text +
rodata + the initial values of data; RAM = data + bss). It then lists every soft-float helper
(``__aeabi_f*``, ``__aeabi_d*``, int/float conversions) the agent's objects call, and from
which function. With ``--qemu`` it also boots the default build under QEMU (``-icount
shift=0``: one instruction per nanosecond) and reads the example's own measurement of the
agent's passes (``demo_cost``), idle and while a stream runs.

    PYTHONPATH=. .venv/bin/python bench/footprint.py [--qemu] [--build-root build/footprint]
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "firmware" / "examples" / "minimal"
TOOLCHAIN = REPO / "firmware" / "platform" / "cortex_m" / "arm-none-eabi.cmake"
# A small MCU's sizes: 32 parameters, 256-byte payloads, 2 streams of 8 ranges, 4 regions.
SMALL_CONFIG = (
    "FW_PARAM_MAX=32;FW_MAX_PAYLOAD=256;FW_STREAM_MAX=2;FW_STREAM_RANGES_MAX=8;"
    "FW_MEM_REGIONS_MAX=4;FW_LOG_TEXT_MAX=96;FW_CYCLE_HOOKS_MAX=4;FW_PROTO_TABLES_MAX=6"
)
SOFT_FLOAT = re.compile(r"^__aeabi_(f\w+|d\w+|[iu]i?2[fd]|u?l2[fd]|[fd]2\w+)$")
MAP_LINE = re.compile(r"^\s+(\S+)?\s+0x([0-9a-fA-F]+)\s+0x([0-9a-fA-F]+)\s+(\S.*)$")


@dataclass
class Usage:
    flash: int = 0  # text + rodata (+ data's initial values, counted apart)
    data: int = 0
    bss: int = 0

    @property
    def flash_total(self) -> int:
        return self.flash + self.data

    @property
    def ram(self) -> int:
        return self.data + self.bss


@dataclass
class Build:
    name: str
    directory: Path
    config: str  # fw_config.h overrides, NAME=VALUE;...
    parts: dict[str, Usage] = field(default_factory=dict)

    @property
    def elf(self) -> Path:
        return self.directory / "minimal.elf"

    @property
    def map(self) -> Path:
        return self.directory / "minimal.map"

    @property
    def archive(self) -> Path:
        return self.directory / "fw_agent" / "libfw_agent.a"


def run(command: list[str]) -> str:
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        sys.exit(f"{' '.join(command[:3])} failed:\n{result.stdout}{result.stderr}")
    return result.stdout


def build(target: Build) -> None:
    if not (target.directory / "CMakeCache.txt").is_file():
        run(["cmake", "-S", str(EXAMPLE), "-B", str(target.directory),
             f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}", "-DCMAKE_BUILD_TYPE=MinSizeRel",
             f"-DFW_CONFIG={target.config}"])
    run(["cmake", "--build", str(target.directory), "-j2"])


def part_of(path: str) -> str:
    if "libfw_agent.a(" in path:
        return "agent"
    library = re.search(r"(lib(c|c_nano|m|gcc|g|nosys)\.a)\(", path)
    if library:
        return library.group(1)
    if "fw_cm_board" in path:
        return "board"
    if "minimal.dir" in path:
        return "example"
    return "other"


def kind_of(section: str) -> str | None:
    if section.startswith((".text", ".rodata", ".ARM.ex", ".isr_vector", ".glue", ".vfp11")):
        return "flash"
    if section.startswith(".data") or section == "fw_protected":
        return "data"
    if section.startswith(".bss") or section == "COMMON":
        return "bss"
    return None


def map_usage(map_path: Path) -> dict[str, Usage]:
    """Bytes per part and kind, from the input sections of the map's memory map."""
    parts: dict[str, Usage] = {}
    in_map = False
    section = ""
    for line in map_path.read_text().splitlines():
        if line.startswith("Linker script and memory map"):
            in_map = True
            continue
        if not in_map:
            continue
        if re.match(r"^ (\S+)$", line):  # a long input-section name on a line of its own
            section = line.strip()
            continue
        match = MAP_LINE.match(line)
        if match is None or (match.group(1) is None and not section):
            continue
        name = match.group(1) or section
        section = ""
        size = int(match.group(3), 16)
        kind = kind_of(name)
        if kind is None or size == 0 or "(size before relaxing)" in line:
            continue
        usage = parts.setdefault(part_of(match.group(4)), Usage())
        setattr(usage, kind, getattr(usage, kind) + size)
    return parts


def soft_float_calls(archive: Path) -> list[tuple[str, str, str]]:
    """(object, function, helper) for every soft-float helper the agent's objects call."""
    found: list[tuple[str, str, str]] = []
    current_object = ""
    current_section = ""
    for line in run(["arm-none-eabi-objdump", "-r", str(archive)]).splitlines():
        if "file format" in line:
            current_object = line.split(":")[0]
        elif line.startswith("RELOCATION RECORDS FOR ["):
            current_section = line[len("RELOCATION RECORDS FOR ["):-2]
        else:
            fields = line.split()
            if len(fields) == 3 and SOFT_FLOAT.match(fields[2]):
                function = current_section.removeprefix(".text.")
                entry = (current_object, function, fields[2])
                if entry not in found:
                    found.append(entry)
    return found


def print_build(target: Build) -> None:
    print(f"\n== {target.name}: minimal example, -Os, Cortex-M3 soft float"
          f"{' (' + target.config.replace(';', ' ') + ')' if target.config else ''}")
    print("the agent's objects (arm-none-eabi-size libfw_agent.a):")
    for line in run(["arm-none-eabi-size", "-t", str(target.archive)]).splitlines():
        print("   " + line.replace(f" (ex {target.archive})", ""))
    print("linked into minimal.elf (from the map; flash = code + constants + data's initial "
          "values, RAM = data + bss):")
    print(f"   {'part':<10} {'code+const':>10} {'data':>7} {'bss':>7} {'flash':>7} {'RAM':>7}")
    for name in sorted(target.parts, key=lambda n: (n != "agent", n)):
        usage = target.parts[name]
        if usage.flash or usage.data or usage.bss:
            print(f"   {name:<10} {usage.flash:>10} {usage.data:>7} {usage.bss:>7} "
                  f"{usage.flash_total:>7} {usage.ram:>7}")
    print("   " + run(["arm-none-eabi-size", str(target.elf)]).splitlines()[-1].split("\t/")[0]
          + "   (whole image: text data bss dec)")


def measure_on_qemu(target: Build, seconds: float) -> None:
    """The example's demo_cost under QEMU, idle and with a stream of two variables."""
    from firmware_bridge.qemu import QemuBoard, connect_when_up
    from firmware_bridge.schemes import open_target
    from workbench.acquire.session import Session
    from workbench.introspect.program import Program

    program = Program.load(target.elf, target.map)
    with QemuBoard.start(target.elf) as board, \
            connect_when_up(board.url, open_target, timeout=5.0) as live:
        session = Session(program, live)
        time.sleep(0.5)

        def sample(label: str) -> None:
            idle, cycle, agent = [], [], []
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline:
                cost = session.read("demo_cost")
                idle.append(cost["idle_pass_ns"])
                cycle.append(cost["cycle_pass_ns"])
                agent.append(cost["agent_cycle_ns"])
                time.sleep(0.02)
            hooks = session.read("sched_stats.last_cycle_ns")
            print(f"   {label:<28} agent per cycle {statistics.median(agent):>6.0f} "
                  f"(max {max(agent)}), idle pass {min(idle):>5} .. {max(idle)}, "
                  f"example's cycle hook {hooks}")

        print(f"\n== per pass under QEMU -icount shift=0 (ns = instructions, 40 ns steps), "
              f"{target.name}:")
        sample("STATUS every 500 ms")
        assert live.streams is not None
        streamer = live.streams.open()
        try:
            ranges = [(program.resolve(name).address, 4) for name in ("demo_sine",
                                                                       "demo_state.phase")]
            streamer.start([streamer.configure(0, ranges, divider=1)])
            sample("+ stream of 2 floats/cycle")
        finally:
            streamer.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-root", default=str(REPO / "build" / "footprint"))
    parser.add_argument("--qemu", action="store_true",
                        help="also measure the agent's passes under QEMU")
    parser.add_argument("--seconds", type=float, default=2.0, help="sampling time per case")
    args = parser.parse_args(argv)
    for tool in ("cmake", "arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-objdump"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} not found: install cmake, gcc-arm-none-eabi, binutils-arm-none-eabi")
    root = Path(args.build_root)
    builds = [Build("default sizes", root / "default", ""),
              Build("small sizes", root / "small", SMALL_CONFIG)]
    for target in builds:
        build(target)
        target.parts = map_usage(target.map)
        print_build(target)
    calls = soft_float_calls(builds[0].archive)
    print("\nsoft-float helpers the agent calls: "
          + ("none" if not calls else ""))
    for obj, function, helper in calls:
        print(f"   {obj}: {function} -> {helper}")
    if args.qemu:
        measure_on_qemu(builds[0], args.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
