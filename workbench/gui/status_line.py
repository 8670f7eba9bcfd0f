"""The status bar's link line: state, bytes per second each way, errors, round trip, cycle.

``LinkStatusLine.update_from`` takes a ``LinkStats`` snapshot and the firmware's last
``StatusRecord``; rates are computed from the difference to the previous snapshot.
"""

from __future__ import annotations

import time

from PySide6.QtWidgets import QLabel

from workbench.model.link_worker import LinkState
from workbench.model.records import LinkStats, StatusRecord

STATE_COLOURS = {
    LinkState.CONNECTED: "#1b7f2a",
    LinkState.CONNECTING: "#a06000",
    LinkState.RECONNECTING: "#b00020",
    LinkState.DISCONNECTED: "#666666",
}


class LinkStatusLine:
    def __init__(self) -> None:
        self.state_label = QLabel()
        self.traffic_label = QLabel()
        self.errors_label = QLabel()
        self.timing_label = QLabel()
        self._previous: tuple[float, int, int] | None = None
        self.set_state(LinkState.DISCONNECTED, "")

    def widgets(self) -> list[QLabel]:
        return [self.state_label, self.traffic_label, self.errors_label, self.timing_label]

    def set_state(self, state: LinkState, message: str) -> None:
        colour = STATE_COLOURS[state]
        self.state_label.setText(f"<b style='color:{colour}'>● {state.value}</b>")
        self.state_label.setToolTip(message)
        if state is not LinkState.CONNECTED:
            self._previous = None

    def update_from(self, stats: LinkStats | None, status: StatusRecord | None) -> None:
        if stats is None:
            self.traffic_label.setText("")
            self.errors_label.setText("")
            self.timing_label.setText("")
            return
        now = time.monotonic()
        tx_rate = rx_rate = 0.0
        if self._previous is not None:
            then, tx, rx = self._previous
            elapsed = max(now - then, 1e-3)
            tx_rate = (stats.tx_bytes - tx) / elapsed
            rx_rate = (stats.rx_bytes - rx) / elapsed
        self._previous = (now, stats.tx_bytes, stats.rx_bytes)
        self.traffic_label.setText(f"↑ {tx_rate:,.0f} B/s  ↓ {rx_rate:,.0f} B/s")
        errors = stats.crc_errors + stats.bad_frames
        self.errors_label.setText(
            f"frame errors {errors}  lost {stats.lost_frames}  timeouts {stats.timeouts}")
        rtt = f"{stats.last_rtt_s * 1000:.2f} ms" if stats.last_rtt_s is not None else "–"
        cycle = "cycle –"
        if status is not None:
            cycle = (f"cycle {status.last_cycle_ns / 1000:.1f} µs (max "
                     f"{status.max_cycle_ns / 1000:.1f})  overruns {status.overruns}")
        self.timing_label.setText(f"rtt {rtt}  {cycle}")
