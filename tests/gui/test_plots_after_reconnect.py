"""Plots after a failed connect and a new one: every curve draws samples of the new link.

The status line must count what is drawn: it names the curves that get samples and says why
any other does not.
"""

from __future__ import annotations

from gui_helpers import ask, free_port, wait_connected

from workbench.model.link_worker import LinkSettings

PATHS = ["sched_stats.cycle_counter", "fw_led_blink_ms"]


def drawn_times(view, path: str):
    """The times the plot's curve for ``path`` shows now (empty if none)."""
    x, _y = view.items[path].getData()
    return [] if x is None else list(x)


def latest_drawn(window) -> tuple[float, ...]:
    view = window.plots.views[0]
    return tuple(drawn_times(view, p)[-1] if drawn_times(view, p) else -1.0 for p in PATHS)


def wait_drawing(qtbot, window) -> None:
    """Wait until every curve of the first plot shows samples, and new ones twice over."""
    qtbot.waitUntil(lambda: min(latest_drawn(window)) >= 0, timeout=15000)
    for _ in range(2):
        before = latest_drawn(window)
        qtbot.waitUntil(lambda b=before: all(now != then for now, then in
                                             zip(latest_drawn(window), b, strict=True)),
                        timeout=15000)


def drawn_values(view, path: str) -> list[float]:
    _x, y = view.items[path].getData()
    return [] if y is None else list(y)


def test_plots_stream_again_after_a_refused_connect_then_the_simulation(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    ask(qtbot, window, window.connection.write_path, "fw_led_blink_ms", "700",
        timeout=15000)  # not saved
    window.plots.add_plot(PATHS)
    wait_drawing(qtbot, window)
    view = window.plots.views[0]
    # A few seconds of history: the new link's clock starts again at zero, below them.
    qtbot.waitUntil(lambda: drawn_times(view, PATHS[1])[-1] > 4.0, timeout=20000)
    assert set(drawn_values(view, PATHS[1])) == {700.0}

    refused = f"socket://127.0.0.1:{free_port()}"  # nobody listens there
    window.connect_to(LinkSettings(refused))
    qtbot.waitUntil(lambda: any(refused in w for w in window.warnings), timeout=15000)
    window.connect_to(LinkSettings(sim_url))  # a new simulation: the value is 500 again
    wait_connected(qtbot, window)
    wait_drawing(qtbot, window)
    # What is drawn is the new link's: its values, in time order.
    qtbot.waitUntil(lambda: set(drawn_values(view, PATHS[1])) == {500.0}, timeout=5000)
    times = drawn_times(view, PATHS[1])
    assert times == sorted(times)
    assert "2 variable(s)" in window.plots.status.text()
