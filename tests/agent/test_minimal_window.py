"""The window on the agent's minimal example under QEMU: a firmware that is not a humanoid.

Tree, watch list, plots (streamed), parameters and the firmware log work on it; the robot view
and the command bar are hidden, since it reports neither motion commands nor a body.
"""

from __future__ import annotations

from workbench.model.link_worker import LinkSettings, LinkState

CONNECT_MS = 30_000


def parameter_names(table) -> set[str]:  # type: ignore[no-untyped-def]
    """Every parameter row's full name in the Parameters panel (rows sit in module groups;
    a row's tool tip holds the full name)."""
    names: set[str] = set()
    for i in range(table.topLevelItemCount()):
        group = table.topLevelItem(i)
        names.update(group.child(j).toolTip(0) for j in range(group.childCount()))
    return names


def test_the_window_works_on_the_minimal_example(qtbot, window, served) -> None:
    window.connect_to(LinkSettings(served.url, str(served.elf), str(served.map)))
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.CONNECTED
                    and window.bridge.info is not None, timeout=CONNECT_MS)
    assert not window.docks["robot"].isVisible()
    assert not window.docks["commands"].isVisible()
    assert window.docks["tree"].isVisible() and window.plots.isVisible()
    tree = window.tree.model
    qtbot.waitUntil(lambda: tree.index_of_path("demo_sine").isValid(), timeout=10_000)
    # Parameters: the example's three, listed from its registry.
    wanted = {"demo.amplitude", "demo.frequency_hz", "demo.report_every"}
    qtbot.waitUntil(lambda: wanted <= parameter_names(window.params.table), timeout=10_000)
    # Watch list and a streamed plot of the moving sine, stamped with target time.
    window.watch.model.add_paths(["demo_sine"])
    entry = window.watch.model.watch.entries[0]
    qtbot.waitUntil(lambda: bool(entry.value), timeout=10_000)
    window.plots.add_plot(["demo_sine"])
    store = window.plots.store
    qtbot.waitUntil(lambda: store.count("demo_sine") > 50, timeout=20_000)
    times, values = store.view("demo_sine")
    assert times[-1] > times[0] and len(set(values.tolist())) > 10
    assert window.plots.acquisition_mode == "stream"
    # The firmware's own log reaches the protocol log.
    qtbot.waitUntil(lambda: any(e.kind == "firmware" for e in window.log.entries()),
                    timeout=15_000)
