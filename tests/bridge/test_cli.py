"""The info, params and log commands, in-process (``main([...])``) and as subprocesses.

Against the simulated robot (with a parameter file in the test's directory) and the POSIX
firmware; errors must be one line on stderr, a non-zero exit and no traceback.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bridge_support import sim_url
from elf_facts import gnu_build_id

from firmware_bridge.native import SIM_LIBRARY, SIM_MAP
from workbench.cli import main

pytestmark = pytest.mark.timeout(60)
REPO = Path(__file__).resolve().parents[2]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_json_on_sim(tmp_path, capsys, native_file) -> None:
    code, out, err = run_cli(capsys, "info", sim_url(tmp_path / "p.bin"), "--json")
    assert code == 0, err
    facts = json.loads(out)
    assert facts["protocol_version"] == 1
    assert facts["firmware"] == "humanoid-core"
    assert facts["firmware_version"] == "0.1.0"
    assert bytes.fromhex(facts["build_id"]) == gnu_build_id(native_file(SIM_LIBRARY))
    assert facts["byte_order"] in ("little", "big")
    assert facts["address_size"] == 8
    assert facts["max_payload"] >= 128
    assert facts["cycle_period_ms"] == 10
    # Sampled over the default half second: the real-time simulation runs 100 cycles/s.
    assert facts["cycle_counter"] >= 30 and facts["overruns"] == 0
    assert 70 <= facts["cycle_rate_hz"] <= 130
    assert Path(facts["elf"]) == native_file(SIM_LIBRARY)
    assert Path(facts["map"]) == native_file(SIM_MAP)
    assert facts["link"]["rx_frames"] >= 2


def test_info_text_over_tcp(posix_firmware, capsys) -> None:
    firmware = posix_firmware("tcp")
    code, out, err = run_cli(capsys, "info", firmware.url, "--sample", "0")
    assert code == 0, err
    assert "humanoid-core 0.1.0" in out
    assert "little-endian, 8-byte addresses" in out
    assert "elf" not in out.split()  # no bundled ELF over a socket


def test_params_list_set_save_and_get(tmp_path, capsys) -> None:
    url = sim_url(tmp_path / "p.bin")
    code, out, err = run_cli(capsys, "params", url, "--json")
    assert code == 0, err
    listed = {p["name"]: p for p in json.loads(out)}
    assert listed["core.led_blink_ms"]["type"] == "u16"
    assert listed["core.led_blink_ms"]["min"] == 20
    assert listed["core.cycle_period_us"]["read_only"] is True

    code, out, err = run_cli(
        capsys, "params", url, "core.led_blink_ms=900", "core.warn_overruns=off", "--save"
    )
    assert code == 0, err
    assert "core.led_blink_ms = 900 ms" in out and "core.warn_overruns = false" in out

    # a fresh start of the simulated robot loads the saved values
    code, out, err = run_cli(
        capsys, "params", url, "core.led_blink_ms", "core.warn_overruns", "--json"
    )
    assert code == 0, err
    assert json.loads(out) == {"core.led_blink_ms": 900, "core.warn_overruns": False}

    code, out, err = run_cli(capsys, "params", url, "core.cycle_warn_fraction=0.25")
    assert code == 0, err
    assert out.strip() == "core.cycle_warn_fraction = 0.25"

    code, out, _ = run_cli(capsys, "params", url)
    assert code == 0
    header, *rows = (line.split() for line in out.splitlines())
    assert header == ["id", "name", "type", "value", "min", "max", "default", "unit", "flags"]
    row = next(r for r in rows if r[1] == "core.led_blink_ms")
    assert row[2:] == ["u16", "900", "20", "5000", "500", "ms", "saved"]


@pytest.mark.parametrize(
    "item,message",
    [
        ("core.led_blink_ms=1", "outside its range [20, 5000]"),
        ("core.led_blink_ms=fast", "is not an integer"),
        ("core.cycle_warn_fraction=nan", "not a finite number"),
        ("core.warn_overruns=maybe", "is not a boolean"),
        ("core.cycle_period_us=5", "read-only"),
        ("core.led_blink=5", "did you mean core.led_blink_ms"),
    ],
)
def test_params_errors_are_one_clear_line(tmp_path, capsys, item: str, message: str) -> None:
    url = sim_url(tmp_path / "p.bin")
    code, out, err = run_cli(capsys, "params", url, "core.led_blink_ms=700", item)
    assert code == 1
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    # nothing was set: the whole command was checked before anything was sent
    code, out, _ = run_cli(capsys, "params", url, "core.led_blink_ms", "--json")
    assert json.loads(out) == {"core.led_blink_ms": 500}


@pytest.mark.parametrize(
    "argv,message",
    [
        (["info", "socket://127.0.0.1:1"], "cannot open socket://127.0.0.1:1"),
        (["info", "nosuch://thing"], "cannot open nosuch://thing"),
        (["log", "sim://?storage=none", "--level", "loud"], "unknown log level"),
    ],
)
def test_link_and_argument_errors(capsys, argv: list[str], message: str) -> None:
    code, _, err = run_cli(capsys, *argv)
    assert code == 1
    assert err.startswith("workbench: error: ") and message in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("command", "missing"), [
    ("info", "no handshake"), ("params", "no parameters"), ("log", "no firmware log"),
])
def test_protocol_commands_on_a_memory_only_link_say_what_is_missing(
        capsys, native_file, command: str, missing: str) -> None:
    url = f"elf://{native_file(SIM_LIBRARY)}"
    code, out, err = run_cli(capsys, command, url)
    assert code == 1 and out == ""
    assert err.strip() == (f"workbench: error: {url}: {missing} over this link "
                           "(memory access only: read and write work)")


def _cli_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _wait_for_text(path: Path, text: str, process: subprocess.Popen, timeout: float) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        content = path.read_text(errors="replace")
        if text in content:
            return content
        if process.poll() is not None:
            break
        time.sleep(0.02)
    raise AssertionError(f"{text!r} not seen in {path.name}: {path.read_text(errors='replace')}")


def test_log_command_as_a_subprocess_shows_warnings(posix_firmware, tmp_path) -> None:
    firmware = posix_firmware("pty")
    out_path, err_path = tmp_path / "log.out", tmp_path / "log.err"
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        cli = subprocess.Popen(
            [sys.executable, "-m", "workbench.cli", "log", firmware.url,
             "--level", "warning", "--seconds", "20"],
            stdout=out, stderr=err, env=_cli_env(), cwd=tmp_path,
        )
    try:
        _wait_for_text(err_path, "following the log", cli, timeout=15)
        firmware.process.send_signal(signal.SIGSTOP)
        time.sleep(0.05)  # the stall that makes the timer overrun
        firmware.process.send_signal(signal.SIGCONT)
        line = _wait_for_text(out_path, "overrun", cli, timeout=10)
        assert "WARNING" in line
        cli.send_signal(signal.SIGINT)  # Ctrl-C ends it normally
        assert cli.wait(timeout=10) == 0
    finally:
        if cli.poll() is None:
            cli.kill()
            cli.wait()


def test_log_command_ends_after_seconds(tmp_path, capsys) -> None:
    started = time.monotonic()
    code, _, err = run_cli(
        capsys, "log", sim_url(tmp_path / "p.bin"), "--level", "debug", "--seconds", "0.3"
    )
    assert code == 0, err
    assert 0.3 <= time.monotonic() - started < 5
    assert "level debug" in err
