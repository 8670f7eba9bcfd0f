"""Undo and redo of value writes without Qt: the stacks against a scripted target, and the
connection's recorded writes (the value before read from the target) on the simulated robot."""

from __future__ import annotations

import threading
from typing import Any

from connection_support import result_of

from workbench.model.link_worker import LinkSettings, LinkState
from workbench.model.value_undo import ValueUndo, ValueWrite, value_text


class ScriptedTarget:
    """Answers ``restore_path`` at once; refuses the paths in ``refuse``."""

    def __init__(self) -> None:
        self.writes: list[tuple[str, str]] = []
        self.refuse: set[str] = set()

    def restore_path(self, path: str, text: str, done: Any) -> None:
        self.writes.append((path, text))
        if path in self.refuse:
            done(None, ValueError(f"{path} refused"))
        else:
            done(text, None)


def test_undo_writes_the_value_before_and_redo_the_value_after() -> None:
    target = ScriptedTarget()
    changes: list[int] = []
    undo = ValueUndo(target, changed=lambda: changes.append(1))
    assert not undo.can_undo and undo.undo() is None and target.writes == []
    undo.record(ValueWrite("a", "1", "2"))
    undo.record(ValueWrite("b", "0.5", "0.25"))
    assert undo.next_undo() == ValueWrite("b", "0.5", "0.25")
    assert undo.undo().path == "b" and undo.undo().path == "a"
    assert target.writes == [("b", "0.5"), ("a", "1")]
    assert not undo.can_undo and undo.can_redo
    assert undo.redo().path == "a"
    assert target.writes[-1] == ("a", "2")
    assert undo.next_undo().path == "a" and undo.next_redo().path == "b"
    undo.record(ValueWrite("c", "3", "4"))  # a new write: what was undone is gone
    assert not undo.can_redo and undo.next_undo().path == "c"
    assert changes  # the menu hears of each change


def test_a_refused_write_back_keeps_its_step_and_a_no_change_write_is_not_recorded() -> None:
    target = ScriptedTarget()
    undo = ValueUndo(target, depth=3)
    undo.record(ValueWrite("same", "7", "7"))
    assert not undo.can_undo
    target.refuse.add("a")
    undo.record(ValueWrite("a", "1", "2"))
    errors: list[Any] = []
    undo.undo(lambda _result, error: errors.append(error))
    assert isinstance(errors[0], ValueError)
    assert undo.next_undo().path == "a" and not undo.can_redo  # still to be undone
    for name in "wxyz":
        undo.record(ValueWrite(name, "0", "1"))
    assert [undo.undo().path for _ in range(3)] == ["z", "y", "x"] and not undo.can_undo


def test_recorded_writes_read_the_value_before_and_undo_restores_it(
        connection, sim_url) -> None:
    link, events = connection
    link.connect(LinkSettings(sim_url))
    events.wait_state(LinkState.CONNECTED)
    heard: list[ValueWrite] = []
    got = threading.Event()

    def listener(step: ValueWrite) -> None:
        heard.append(step)
        got.set()

    link.add_write_listener(listener)
    undo = ValueUndo(link)
    link.add_write_listener(undo.record)
    for path, text in (("fw_cycle_warn_fraction", "0.05"), ("fw_led_blink_ms", "0x123"),
                       ("fw_flags.mode", "1")):
        before = result_of(link.read_path, path)
        got.clear()
        result_of(link.write_path, path, text)
        assert got.wait(5)
        assert heard[-1].path == path and heard[-1].before == _text(before)
        assert result_of(link.read_path, path) != before
    assert heard[0] == ValueWrite("fw_cycle_warn_fraction", "0.800000011920929",
                                  "0.05000000074505806")
    assert heard[1].after == "291"  # 0x123 as read back
    for path, value in (("fw_flags.mode", 0), ("fw_led_blink_ms", 500),
                        ("fw_cycle_warn_fraction", 0.800000011920929)):
        result_of(undo.undo)
        assert result_of(link.read_path, path) == value  # the exact value it had
    assert not undo.can_undo
    result_of(undo.redo)
    assert result_of(link.read_path, "fw_cycle_warn_fraction") == 0.05000000074505806
    count = len(heard)
    result_of(link.restore_path, "fw_led_blink_ms", "600")  # undo's own writes: not recorded
    assert len(heard) == count
    link.remove_write_listener(listener)


def test_value_texts_parse_back_to_the_same_value(connection, sim_url) -> None:
    link, events = connection
    link.connect(LinkSettings(sim_url))
    events.wait_state(LinkState.CONNECTED)
    session = link.info.session
    codec = session.codec
    state = session.resolve("robot_buses[1].state")  # an enum: its number, names or not
    assert value_text(codec, state, 2) == "2" and codec.parse(state.type, "2") == 2
    fraction = session.resolve("fw_cycle_warn_fraction")
    for value in (0.1, -1e-40, 3.4028234663852886e38, float("nan")):
        text = value_text(codec, fraction, value)
        back = codec.parse(fraction.type, text)
        assert back == value or (back != back and value != value)
    name = session.resolve("fw_led_blink_ms")
    assert value_text(codec, name, 123) == "123"
    assert value_text(codec, name, b'say "hi"\0junk') == '"say "hi""'  # one pair is stripped


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(int(value))
