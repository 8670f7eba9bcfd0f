"""``workbench qemu``: run the firmware on an emulated Cortex-M board and print where to connect.

Builds the humanoid's Cortex-M image if no ``--elf`` is given (the CMake cross build,
incremental); ``--elf minimal`` builds the agent's minimal example instead, and ``--elf PATH``
runs any ELF linked for the board (one without servo buses too). It then starts
``qemu-system-arm`` with the PC UART on a local TCP socket and ``-icount`` for deterministic
timing, prints the ``socket://`` URL (and with ``--gdb`` the ``gdb://`` URL of QEMU's gdbstub)
and, without ``--no-gui``, opens the workbench window on the board (with the image's ELF and
map); QEMU is stopped when the window closes, or on Ctrl-C or SIGTERM. ``--servo emulator``
puts the Python Dynamixel servo emulator on both servo UARTs; ``--body`` runs the board in
virtual-time lockstep with the simulated body instead (``firmware_bridge.hil``: the body's IMU
and servos on the board): the window opens it as ``hil://`` (the same as ``workbench gui
hil://``: robot view, pushes, command bar, plots over the board's PC UART), ``--no-gui``
serves the board's PC UART on a local ``socket://`` port and prints that URL. Without Qt
(PySide6) the command says so and behaves as with ``--no-gui``. Also runnable on its own as
``python -m workbench.cli.cmd_qemu``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from firmware_bridge.qemu import (
    BUNDLED_IMAGES,
    DEFAULT_BOARD,
    DEFAULT_ICOUNT,
    HUMANOID_IMAGE,
    SUPPORTED_BOARDS,
    CortexMImage,
    QemuBoard,
    QemuError,
    build_named,
)
from firmware_bridge.servo_bridge import ServoBridge

from .common import UserError

EMULATOR = "emulator"


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("qemu", help="run the firmware on an emulated Cortex-M board")
    add_arguments(parser)
    parser.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--board", default=DEFAULT_BOARD, choices=SUPPORTED_BOARDS,
                        help=f"QEMU machine (default {DEFAULT_BOARD})")
    parser.add_argument("--elf", default=HUMANOID_IMAGE, metavar="PATH|NAME",
                        help="firmware ELF to run, or the name of an image to build: "
                             f"{' or '.join(BUNDLED_IMAGES)} (default {HUMANOID_IMAGE})")
    parser.add_argument("--build-dir",
                        help="where to build a named image (default build/cortex_m for the "
                             "humanoid, build/NAME for an example)")
    parser.add_argument("--port", type=int, default=0, help="TCP port of the PC UART (0: any)")
    parser.add_argument("--gdb", action="store_true", help="also open QEMU's gdbstub")
    parser.add_argument("--gdb-port", type=int, default=0, help="gdbstub port (0: any)")
    parser.add_argument("--servo", metavar="CHARDEV", action="append",
                        help="QEMU chardev of a servo UART, e.g. tcp:127.0.0.1:5001: the first "
                             "for bus 0, a second for bus 1; 'emulator' connects both buses to "
                             "the Python servo emulator (firmware_bridge.servo_bridge)")
    parser.add_argument("--icount", default=DEFAULT_ICOUNT,
                        help=f"QEMU -icount setting (default {DEFAULT_ICOUNT})")
    parser.add_argument("--body", action="store_true",
                        help="drive the simulated body in virtual-time lockstep "
                             "(firmware_bridge.hil): the body's IMU and servos on the board; "
                             "the window opens it as hil://, --no-gui serves its PC UART on "
                             "the printed socket:// URL")
    parser.add_argument("--seed", type=int, default=0, help="with --body: sensor-noise seed")
    parser.add_argument("--no-gui", action="store_true",
                        help="print the socket:// URL for the CLI instead of opening the GUI")
    parser.add_argument("--quit-after", type=float, metavar="SECONDS",
                        help="close the window after this many seconds (smoke tests)")


def _terminate(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)  # unwinds through the finally that stops QEMU


def _gui_runner() -> Any:
    """The window's entry point, or None (with a note) when Qt is not installed."""
    try:
        from workbench.gui.app import GuiOptions
        from workbench.gui.app import run as run_gui
    except ImportError as exc:
        print(f"workbench qemu: the GUI is not available ({exc}); running as with --no-gui",
              file=sys.stderr)
        return None
    return lambda **options: run_gui(GuiOptions(**options))


def _servo_chardevs(values: list[str] | None) -> tuple[list[str], ServoBridge | None]:
    """The servo UARTs' chardevs, and the servo emulator if one was asked for."""
    values = list(values or [])
    if EMULATOR not in values:
        return values, None
    if values != [EMULATOR]:
        raise UserError("--servo emulator connects both buses; give no other --servo with it")
    bridge = ServoBridge()
    return bridge.chardevs, bridge


def _image(choice: str, build_dir: str | None) -> CortexMImage:
    """The image --elf names: a bundled one (built, incrementally) or an ELF on disk. A path
    wins over a name, so an ELF file called "minimal" still runs as given."""
    path = Path(choice)
    if choice in BUNDLED_IMAGES and not path.is_file():
        return build_named(choice, build_dir)
    return CortexMImage(path, path.with_suffix(".map"))


def _connect_hint(url: str, elf: Path, map_path: Path | None) -> str:
    """The commands that attach to the board, for the terminal."""
    map_option = f" --map {map_path}" if map_path is not None else ""
    return (f"connect with: workbench info {url}   |   workbench read {url} NAME --elf {elf}"
            f"{map_option}   |   workbench gui {url} --elf {elf}{map_option}"
            "   (Ctrl-C stops QEMU)")


def _body_url(args: argparse.Namespace, image: CortexMImage) -> str:
    """The ``hil://`` URL of the run ``--body`` asks for: the image named only when it is not
    the humanoid's default build, which ``hil://`` builds itself."""
    from firmware_bridge.hil.port import hil_url

    default = args.elf == HUMANOID_IMAGE and args.build_dir is None
    return hil_url(None if default else image.elf.absolute(), seed=args.seed)


def _run_with_body(args: argparse.Namespace, gui: Any) -> int:
    """The board in lockstep with the body. With the window: the window opens ``hil://``,
    which runs the board and hands the window the body (robot view, pushes). Without it: the
    board's PC UART served on a local ``socket://`` port for the CLI."""
    from firmware_bridge.hil import HilError, HilRobot
    from firmware_bridge.hil.serve import PcServer

    if args.servo:
        raise UserError("--body puts the body's servos on both buses; give no --servo with it")
    try:
        image = _image(args.elf, args.build_dir)  # built here: a build error is the CLI's
    except QemuError as exc:
        raise UserError(str(exc)) from None
    if gui is not None:
        url = _body_url(args, image)
        print(url, flush=True)
        print(f"elf: {image.elf}", flush=True)
        return int(gui(url=url, elf=None, map_path=None, quit_after=args.quit_after) or 0)
    try:
        robot = HilRobot(image.elf, seed=args.seed)
    except HilError as exc:
        raise UserError(str(exc)) from None
    server = PcServer(robot).start()
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        print(server.url, flush=True)
        print(f"elf: {image.elf}", flush=True)
        print(_connect_hint(server.url, image.elf, image.map if image.map.is_file() else None),
              file=sys.stderr, flush=True)
        while server.alive:
            server.wait(0.5)
        if server.failure is not None:
            raise UserError(f"the lockstep run stopped: {server.failure}")
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        server.close()
        robot.close()
        signal.signal(signal.SIGTERM, previous)


def run(args: argparse.Namespace) -> int:
    gui = None if args.no_gui else _gui_runner()
    if args.body:
        return _run_with_body(args, gui)
    chardevs, bridge = _servo_chardevs(args.servo)
    try:
        elf = _image(args.elf, args.build_dir).elf
        board = QemuBoard.start(
            elf, board=args.board, port=args.port, gdb=args.gdb, gdb_port=args.gdb_port,
            servo=chardevs, icount=args.icount or None,
        )
    except QemuError as exc:
        if bridge is not None:
            bridge.close()
        raise UserError(str(exc)) from None
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        print(board.url, flush=True)
        if board.gdb_url:
            print(board.gdb_url, flush=True)
        print(f"elf: {elf}", flush=True)
        if gui is not None:
            return int(gui(url=board.url, elf=str(elf),
                           map_path=str(board.map_path) if board.map_path else None,
                           quit_after=args.quit_after) or 0)
        print(_connect_hint(board.url, elf, board.map_path), file=sys.stderr, flush=True)
        code = board.process.wait()
        if code != 0:
            detail = board.stderr_text.strip().splitlines()
            raise UserError(f"QEMU exited with code {code}: {detail[-1] if detail else ''}")
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        board.stop()
        if bridge is not None:
            bridge.close()
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="workbench qemu", description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except UserError as exc:
        print(f"workbench: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
