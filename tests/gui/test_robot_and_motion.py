"""The robot view and the motion command bar against the real simulated robot (sim://).

The view's frame rate is counted over a second of the time its threads were given (wall
time less their waits for a CPU, ``load_support``); a push from the bar must show
as a fall in the view's ground truth; the direction pad must make the body step (ground-truth
foot contacts and distance); the special-action list must be the firmware's own. A target
without a body gets the view's note and no body controls.
"""

from __future__ import annotations

import pytest
from gui_helpers import ask, wait_connected
from load_support import ThreadClock, thread_named

from workbench.gui.robot_view import NO_BODY_NOTE
from workbench.model import commands as cmd
from workbench.model.link_worker import LinkSettings

MIN_FRAME_HZ = 30.0



def test_robot_view_runs_at_30_hz_and_shows_a_fall_after_a_push(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view = window.robot_view
    assert view.views.isVisible() and not view.note.isVisible()
    qtbot.waitUntil(lambda: view.frames > 0 and view.front.frames_painted > 0, timeout=5000)
    frames, painted, sim_start = view.frames, view.side.frames_painted, view.truth.time_s
    # Per second the picture's two threads were given: the wall time less the longer of
    # their waits for a CPU (a job beside the test keeps them waiting, it does not make the
    # view slower); unloaded, the wall time itself.
    gui, sampler = ThreadClock().start(), ThreadClock(thread_named("body-sampler")).start()
    qtbot.wait(1000)  # the measurement window itself, not a wait for something to happen
    got_gui, got_sampler = gui.stop(), sampler.stop()
    elapsed = got_gui.wall_s - max(got_gui.waited_s, got_sampler.waited_s)
    rate = (view.frames - frames) / elapsed
    paint_rate = (view.side.frames_painted - painted) / elapsed
    assert rate >= MIN_FRAME_HZ, f"robot view at {rate:.1f} Hz ({got_gui}, {got_sampler})"
    assert paint_rate >= MIN_FRAME_HZ, f"side view painted at {paint_rate:.1f} Hz"
    assert view.truth.time_s - sim_start > 0.5  # the pictures follow a running body
    assert not view.truth.fallen and "upright" in view.truth_label.text()

    bar = window.commands
    bar.push_direction.setValue(0)
    bar.push_strength.setValue(12.0)
    bar.buttons["Push"].click()
    qtbot.waitUntil(lambda: view.truth.fallen, timeout=8000)
    qtbot.waitUntil(lambda: "FALLEN" in view.truth_label.text(), timeout=2000)
    assert view.truth.pitch_deg > 30  # pushed from behind: it falls forwards

    bar.buttons["Reset standing"].click()
    qtbot.waitUntil(lambda: not view.truth.fallen and view.truth.tilt_deg < 5, timeout=5000)
    bar.buttons["Lay on back"].click()
    qtbot.waitUntil(lambda: view.truth.fallen and view.truth.pitch_deg < -60, timeout=5000)


def test_the_bar_pushes_for_as_long_as_asked_building_up_and_refuses_a_bad_build_up(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    world = window.bridge.info.robot.world
    bar = window.commands
    messages: list[str] = []
    bar.message.connect(messages.append)
    bar.push_direction.setValue(90)
    bar.push_strength.setValue(22.5)
    bar.push_duration.setValue(4.0)
    bar.push_rise.setValue(5.0)  # longer than the push: refused, nothing pushed
    bar.buttons["Push"].click()
    # Refused before anything is sent to the link worker, so nothing can be on its way.
    assert messages and "build-up" in messages[-1]
    assert world.active_push is None

    bar.push_rise.setValue(2.0)
    bar.buttons["Push"].click()
    qtbot.waitUntil(lambda: world.active_push is not None, timeout=5000)
    push = world.active_push
    # 22.5 N s over 4 s of which the first 2 build up: 7.5 N once built up, towards +y.
    assert push.force == pytest.approx([0.0, 7.5, 0.0], abs=1e-9)
    assert push.rise_s == 2.0 and push.end_s - push.start_s == pytest.approx(4.0)
    qtbot.waitUntil(lambda: "7.5 N over 4 s" in messages[-1], timeout=5000)


def test_the_direction_pad_makes_the_body_step(qtbot, window, sim_url) -> None:
    # What the pad must do: set the velocity, start the walk, lift the feet in turn and move
    # the body forward. How far and how well the walk goes is the walk scenarios' business
    # (tests/sim); here the start is gentle (the first steps are short), so the distance is
    # awaited rather than read after a fixed number of steps.
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view = window.robot_view
    qtbot.waitUntil(lambda: view.truth is not None, timeout=5000)
    x0, y0, _ = view.truth.torso_position
    window.commands.buttons["pad ↑"].click()
    expected_vx = window.commands.limits.pad(1, 0, 0)[0]
    assert window.commands.sliders["vx"].value() == round(expected_vx * 1000)
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.motion_state)
                    .walk_velocity[0] > expected_vx * 0.9, timeout=5000)

    single_support: set[str] = set()

    def stepping() -> bool:
        truth = view.truth
        if not truth.fallen and truth.left_foot_contact != truth.right_foot_contact:
            single_support.add("left" if truth.left_foot_contact else "right")
        return len(single_support) == 2

    qtbot.waitUntil(stepping, timeout=15_000)  # stood on each foot alone: it steps
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.motion_state)
                    .walk_steps >= 2, timeout=10_000)

    def walked_forward() -> bool:
        x, y, _ = view.truth.torso_position
        return x - x0 > 0.03 and abs(y - y0) < x - x0  # 3 cm, and forward more than sideways

    qtbot.waitUntil(walked_forward, timeout=20_000)
    assert not view.truth.fallen
    window.commands.buttons["pad stop"].click()
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.motion_state)
                    .walk_velocity == (0.0, 0.0, 0.0), timeout=5000)
    assert all(slider.value() == 0 for slider in window.commands.sliders.values())


def test_special_actions_are_listed_by_the_firmware_and_play(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    bar = window.commands
    qtbot.waitUntil(lambda: bar.special_box.isEnabled(), timeout=5000)
    shown = [bar.special_box.itemText(i) for i in range(bar.special_box.count())]
    from_firmware = ask(qtbot, window, window.connection.special_actions)
    assert shown == from_firmware and len(shown) >= 2
    crouch = shown.index("crouch") if "crouch" in shown else len(shown) - 1
    bar.special_box.setCurrentIndex(crouch)
    bar.buttons["Play"].click()
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.motion_state)
                    .special_playing == crouch, timeout=5000)


def test_a_target_without_a_body_gets_the_note_and_no_body_controls(
        qtbot, window, posix_on_port, posix_files) -> None:
    proc = posix_on_port()
    window.connect_to(LinkSettings(proc.url, posix_files[0], posix_files[1]))
    wait_connected(qtbot, window)
    view = window.robot_view
    assert view.note.isVisible() and view.note.text() == NO_BODY_NOTE
    assert view.sampler is None and not view.views.isVisible()
    assert "Push" not in window.commands.buttons
    assert "Reset standing" not in window.commands.buttons
    assert "Torque on" in window.commands.buttons  # the firmware has motion commands
    assert window.estop_button.isVisible() and window.estop_action.isEnabled()


def test_push_spec_refuses_a_negative_or_nan_strength() -> None:
    with pytest.raises(ValueError, match="non-negative"):
        cmd.PushSpec(0.0, -1.0)
    with pytest.raises(ValueError, match="non-negative"):
        cmd.PushSpec(0.0, float("nan"))
    with pytest.raises(ValueError, match="duration"):
        cmd.PushSpec(0.0, 1.0, 0.0)
    assert cmd.PushSpec(0.0, 3.0, 2.0, 2.0).force_n == pytest.approx(3.0)  # 3 N s over 1 s
