"""The workbench's CLI on the agent's minimal example under QEMU (firmware/examples/minimal).

One ``workbench qemu --elf minimal.elf --no-gui`` serves the example for the module; each test
runs the commands a user would type against the URL it printed: info (a firmware with no
humanoid capability), vars, params (list, set, read back, refused values), log at debug level,
read of the variables that move, and capture --stream of the sine with target timestamps.
"""

from __future__ import annotations

import csv
import itertools
import json

import pytest

from firmware_bridge.protocol import Capability
from firmware_bridge.qemu import connect_when_up
from firmware_bridge.schemes import open_target
from workbench.cli import main


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    capsys.readouterr()
    assert main(list(argv)) == 0, capsys.readouterr().err
    return capsys.readouterr().out


def _params(capsys: pytest.CaptureFixture[str], url: str) -> dict[str, dict]:
    return {p["name"]: p for p in json.loads(_run(capsys, "params", url, "--json"))}


def test_qemu_command_prints_the_url_and_the_elf(served) -> None:
    assert served.url.startswith("socket://127.0.0.1:")
    assert served.lines[1] == f"elf: {served.elf}"


def test_info_names_the_example_and_reports_no_humanoid_capability(served, capsys) -> None:
    info = json.loads(_run(capsys, "info", served.url, "--json", "--sample", "0.3"))
    assert (info["firmware"], info["firmware_version"]) == ("minimal", "1.0.0")
    assert info["anchor_symbol"] == "fw_identity"
    assert set(info["capabilities"]) == {
        "memory", "read_many", "masked_write", "parameters", "log", "status", "streaming"}
    assert info["build_id"]  # the board reports the ELF's GNU build-id
    assert info["cycle_period_ms"] == 10.0
    with connect_when_up(served.url, open_target, timeout=5.0) as target:
        assert not target.hello.capabilities & Capability.MOTION
        assert target.hello.capabilities & Capability.STREAMING


def test_vars_lists_the_examples_variables(served, capsys) -> None:
    listed = {v["name"]: v for v in json.loads(_run(capsys, "vars", str(served.elf), "--map",
                                                    str(served.map), "--json"))}
    assert {"demo_state", "demo_sine", "demo_history", "demo_cost", "fw_identity"} <= set(listed)


def test_the_variables_move_on_the_target(served, capsys) -> None:
    paths = ("demo_state.cycles", "demo_sine", "demo_history", "fw_identity")

    def read() -> dict:  # type: ignore[type-arg]
        return json.loads(_run(capsys, "read", served.url, *paths, "--elf", str(served.elf),
                               "--json"))
    first, second = read(), read()
    assert second["demo_state.cycles"] > first["demo_state.cycles"]
    assert second["demo_sine"] != first["demo_sine"]
    assert len(second["demo_history"]) == 16
    assert first["fw_identity"] == {"name": "minimal", "version": "1.0.0"}


def test_params_list_set_and_read_back(served, capsys) -> None:
    params = _params(capsys, served.url)
    assert {"demo.amplitude", "demo.frequency_hz", "demo.report_every"} <= set(params)
    assert params["demo.frequency_hz"]["unit"] == "Hz"
    assert params["demo.amplitude"]["min"] == 0 and params["demo.amplitude"]["max"] == 100
    assert "demo.amplitude = 2.5" in _run(capsys, "params", served.url, "demo.amplitude=2.5")
    assert _params(capsys, served.url)["demo.amplitude"]["value"] == 2.5
    # Outside [min, max]: refused by the firmware, the value stays.
    capsys.readouterr()
    assert main(["params", served.url, "demo.amplitude=500"]) != 0
    assert _params(capsys, served.url)["demo.amplitude"]["value"] == 2.5
    # The example gives the agent storage (RAM on this board), so SAVE succeeds.
    assert "demo.amplitude = 1" in _run(capsys, "params", served.url, "demo.amplitude=1",
                                        "--save")


def test_log_at_debug_level_shows_the_examples_messages(served, capsys) -> None:
    _run(capsys, "params", served.url, "demo.report_every=10")
    out = _run(capsys, "log", served.url, "--level", "debug", "--seconds", "1.5")
    debug = [line for line in out.splitlines() if "DEBUG" in line and "cycle " in line]
    assert len(debug) >= 3, out
    _run(capsys, "params", served.url, "demo.frequency_hz=1.5")
    out = _run(capsys, "log", served.url, "--level", "info", "--seconds", "0.5")
    assert "DEBUG" not in out


def test_log_hides_messages_sent_before_the_firmware_took_the_level(
        served, capsys, monkeypatch) -> None:
    # The firmware is left at debug level by a previous client; the new client's level
    # change reaches it only after some DEBUG messages are already on the wire.
    from firmware_bridge.messages import LogClient
    _run(capsys, "params", served.url, "demo.report_every=5")
    _run(capsys, "log", served.url, "--level", "debug", "--seconds", "0.3")
    real_set_level = LogClient.set_level
    in_flight: list[object] = []

    def late_set_level(self: LogClient, level: object) -> None:
        with self.subscribe() as early:
            while not in_flight:  # until the firmware has sent one at the old level
                item = early.get(timeout=5.0)
                assert item is not None, "the firmware sent nothing at debug level"
                in_flight.append(item)
        real_set_level(self, level)

    monkeypatch.setattr(LogClient, "set_level", late_set_level)
    out = _run(capsys, "log", served.url, "--level", "info", "--seconds", "0.3")
    assert "DEBUG" in repr(in_flight[0])
    assert "DEBUG" not in out


def test_capture_stream_of_the_sine(served, capsys, tmp_path) -> None:
    _run(capsys, "params", served.url, "demo.amplitude=3", "demo.frequency_hz=2")
    out_csv = tmp_path / "sine.csv"
    _run(capsys, "capture", served.url, "demo_sine", "demo_state.cycles", "--elf", str(served.elf),
         "--seconds", "1.5", "--stream", "-o", str(out_csv))
    with out_csv.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 50
    times = [float(r["target_time_s"]) for r in rows]
    cycles = [float(r["demo_state.cycles"]) for r in rows]
    sine = [float(r["demo_sine"]) for r in rows]
    assert all(b > a for a, b in itertools.pairwise(times))  # target time advances
    assert all(b > a for a, b in itertools.pairwise(cycles))
    # One sample per 10 ms cycle on the target's clock.
    assert (times[-1] - times[0]) == pytest.approx((cycles[-1] - cycles[0]) * 0.01, abs=0.011)
    assert max(sine) > 1.0 and min(sine) < -1.0  # it moves through a whole 2 Hz period
    assert all(abs(v) <= 3.0 + 1e-6 for v in sine)


def test_the_agent_measures_its_own_cost(served, capsys) -> None:
    cost = json.loads(_run(capsys, "read", served.url, "demo_cost", "--elf", str(served.elf),
                           "--json"))["demo_cost"]
    # Under -icount shift=0 a nanosecond is an instruction: a pass costs some hundreds.
    assert 0 < cost["idle_pass_ns"] < 100_000
    assert 0 < cost["agent_cycle_ns"] <= cost["cycle_pass_ns"] < 1_000_000
