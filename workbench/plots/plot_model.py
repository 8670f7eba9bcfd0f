"""The plots' state without Qt: plots, their curves and settings, and their session form.

A ``PlotsState`` is what the session file keeps of the plot area: how plots are arranged
(stacked or tabbed), the history length, whether the A/B cursors are shown, and each plot with
its curves (path, colour, visibility, scale, offset) or, for an XY plot, the variable on the X
axis. ``from_json`` checks every field and raises ``ValueError`` naming the first bad one, so a
damaged session is refused as a whole. ``channel_specs`` lists what the acquisition must
deliver.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from typing import Any

from workbench.acquire.acquisition import ChannelSpec

PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22")
ARRANGEMENTS = ("stacked", "tabbed")
HISTORY_MIN_S, HISTORY_MAX_S = 1.0, 3600.0
_COLOUR = re.compile(r"#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})")


def is_colour(text: object) -> bool:
    """Whether ``text`` is a ``#rgb`` or ``#rrggbb`` colour."""
    return isinstance(text, str) and _COLOUR.fullmatch(text) is not None


@dataclass
class CurveState:
    path: str
    color: str = PALETTE[0]
    visible: bool = True
    scale: float = 1.0
    offset: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return {"path": self.path, "color": self.color, "visible": self.visible,
                "scale": self.scale, "offset": self.offset}

    @classmethod
    def from_json(cls, data: Any) -> CurveState:
        if not isinstance(data, dict) or not isinstance(data.get("path"), str) \
                or not data["path"]:
            raise ValueError(f"plot curve needs a non-empty 'path', got {data!r}")
        color = data.get("color", PALETTE[0])
        if not is_colour(color):
            raise ValueError(f"curve {data['path']}: colour {color!r} is not #rgb or #rrggbb")
        visible = data.get("visible", True)
        if not isinstance(visible, bool):
            raise ValueError(f"curve {data['path']}: 'visible' must be true or false")
        try:
            scale = float(data.get("scale", 1.0))
            offset = float(data.get("offset", 0.0))
        except (TypeError, ValueError):
            raise ValueError(f"curve {data['path']}: scale and offset must be numbers") from None
        if not (math.isfinite(scale) and math.isfinite(offset)):
            raise ValueError(f"curve {data['path']}: scale and offset must be finite")
        return cls(data["path"], color, visible, scale, offset)


@dataclass
class PlotState:
    curves: list[CurveState] = field(default_factory=list)
    x_path: str | None = None  # set: an XY plot of each curve against this variable
    xy: bool = False

    def paths(self) -> list[str]:
        extra = [self.x_path] if self.x_path else []
        return extra + [c.path for c in self.curves]

    def to_json(self) -> dict[str, Any]:
        return {"xy": self.xy, "x_path": self.x_path,
                "curves": [c.to_json() for c in self.curves]}

    @classmethod
    def from_json(cls, data: Any) -> PlotState:
        if not isinstance(data, dict):
            raise ValueError(f"a plot must be an object, got {data!r}")
        curves = data.get("curves", [])
        if not isinstance(curves, list):
            raise ValueError("plot 'curves' must be a list")
        x_path = data.get("x_path")
        if x_path is not None and (not isinstance(x_path, str) or not x_path):
            raise ValueError("plot 'x_path' must be a variable path or null")
        xy = data.get("xy", False)
        if not isinstance(xy, bool):
            raise ValueError("plot 'xy' must be true or false")
        return cls([CurveState.from_json(c) for c in curves], x_path, xy)


@dataclass
class PlotsState:
    plots: list[PlotState] = field(default_factory=list)
    arrangement: str = "stacked"
    history_s: float = 60.0
    divider: int = 1
    cursors: bool = False  # A/B cursors shown
    _colors: Any = field(default=None, repr=False, compare=False)

    def next_color(self, filling: PlotState | None = None) -> str:
        """The first palette colour no curve uses yet (counting ``filling``, a plot being built
        that is not in ``plots`` yet), cycling once all are taken."""
        used = [c.color for p in self.plots for c in p.curves]
        if filling is not None and filling not in self.plots:
            used += [c.color for c in filling.curves]
        if self._colors is None:
            self._colors = itertools.cycle(PALETTE)
        for color in PALETTE:
            if color not in used:
                return color
        return str(next(self._colors))

    def add_curves(self, plot: PlotState, paths: list[str]) -> list[CurveState]:
        """Add paths to ``plot`` (an XY plot takes its first path as X); skips duplicates."""
        added = []
        for path in paths:
            if plot.xy and plot.x_path is None:
                plot.x_path = path
                continue
            if path in [c.path for c in plot.curves] or path == plot.x_path:
                continue
            curve = CurveState(path, self.next_color(plot))
            plot.curves.append(curve)
            added.append(curve)
        return added

    def channel_specs(self) -> list[ChannelSpec]:
        seen: dict[str, None] = {}
        for plot in self.plots:
            for path in plot.paths():
                seen.setdefault(path)
        return [ChannelSpec(path, self.divider) for path in seen]

    def to_json(self) -> dict[str, Any]:
        return {"arrangement": self.arrangement, "history_s": self.history_s,
                "divider": self.divider, "cursors": self.cursors,
                "plots": [p.to_json() for p in self.plots]}

    @classmethod
    def from_json(cls, data: Any) -> PlotsState:
        if data in (None, {}):
            return cls()
        if not isinstance(data, dict):
            raise ValueError("session field 'plots' must be an object")
        arrangement = data.get("arrangement", "stacked")
        if arrangement not in ARRANGEMENTS:
            raise ValueError(f"plots: arrangement {arrangement!r} is not stacked or tabbed")
        history = data.get("history_s", 60.0)
        if not isinstance(history, int | float) or not HISTORY_MIN_S <= history <= HISTORY_MAX_S:
            raise ValueError(f"plots: history_s must be in [{HISTORY_MIN_S:g}, "
                             f"{HISTORY_MAX_S:g}] s")
        divider = data.get("divider", 1)
        if not isinstance(divider, int) or not 1 <= divider <= 65535:
            raise ValueError("plots: divider must be an integer in 1..65535")
        cursors = data.get("cursors", False)
        if not isinstance(cursors, bool):
            raise ValueError("plots: 'cursors' must be true or false")
        plots = data.get("plots", [])
        if not isinstance(plots, list):
            raise ValueError("plots: 'plots' must be a list")
        return cls([PlotState.from_json(p) for p in plots], arrangement, float(history),
                   divider, cursors)
