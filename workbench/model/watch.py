"""The watch list's state: watched paths, display settings, last values, changes and extremes.

Entries are leaves (a dropped struct or array is expanded into its leaves). The list plans one
refresh as a single ``read_many`` over every resolved entry (``plan``), neighbours merged into
contiguous ranges by the read planner the plots share; it runs on the link worker. ``apply``
takes the bytes back, decodes them, marks the entries whose value changed and updates their
min/max since the last reset. An entry remembers its path even when no program is
loaded or the path does not resolve, so a session restored before connecting, or a link that
comes back after a restart, keeps every row.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

from workbench.acquire import planner
from workbench.acquire.session import Session
from workbench.introspect.leaf_values import (
    FORMATS,
    decode_leaf,
    format_leaf,
    is_leaf,
    numeric,
    read_length,
)
from workbench.introspect.program import IntrospectError, Node, Program

from . import target_calls

MAX_EXPANDED_LEAVES = 512  # a dropped struct adds at most this many rows

_ids = itertools.count(1)


@dataclass
class WatchEntry:
    path: str
    fmt: str = "auto"
    scale: float = 1.0
    offset: float = 0.0
    unit: str = ""
    id: int = field(default_factory=lambda: next(_ids))
    node: Node | None = None
    value: Any = None
    text: str = ""
    error: str | None = None
    changed: bool = False
    minimum: float | None = None
    maximum: float | None = None

    def settings(self) -> dict[str, Any]:
        return {"path": self.path, "format": self.fmt, "scale": self.scale,
                "offset": self.offset, "unit": self.unit}

    def reset_extremes(self) -> None:
        self.minimum = self.maximum = None


@dataclass(frozen=True)
class ReadPlan:
    """One refresh: the entries read and the merged ranges that cover them."""

    ids: list[int]
    ranges: list[tuple[int, int]]
    layout: planner.ReadPlan | None = None  # how each entry's bytes lie in ``ranges``

    def entry_bytes(self, data: list[bytes]) -> list[bytes]:
        """Each entry's bytes (in ``ids`` order) from the contents of ``ranges``."""
        if self.layout is None:
            return list(data)
        pieces = self.layout.split(data)
        return [pieces[entry_id] for entry_id in self.ids]


def entry_from_settings(data: dict[str, Any]) -> WatchEntry:
    """An entry from its saved form; ``ValueError`` if the form is wrong."""
    if not isinstance(data, dict) or not isinstance(data.get("path"), str) or not data["path"]:
        raise ValueError(f"watch entry needs a non-empty 'path', got {data!r}")
    fmt = data.get("format", "auto")
    if fmt not in FORMATS:
        raise ValueError(f"watch entry {data['path']}: unknown format {fmt!r}")
    try:
        scale = float(data.get("scale", 1.0))
        offset = float(data.get("offset", 0.0))
    except (TypeError, ValueError):
        raise ValueError(f"watch entry {data['path']}: scale and offset must be numbers") from None
    return WatchEntry(data["path"], fmt, scale, offset, str(data.get("unit", "")))


class WatchList:
    """See the module docstring. Used from one thread (the GUI's)."""

    def __init__(self) -> None:
        self.entries: list[WatchEntry] = []
        self.program: Program | None = None

    def bind(self, program: Program | None) -> None:
        """Resolve every entry against ``program`` (or forget nodes when ``None``)."""
        self.program = program
        for entry in self.entries:
            self._resolve(entry)

    def _resolve(self, entry: WatchEntry) -> None:
        entry.node = None
        if self.program is None:
            entry.error = "no program loaded"
            return
        try:
            node = self.program.resolve(entry.path)
        except IntrospectError as exc:
            entry.error = str(exc)
            return
        if not is_leaf(node) or read_length(node) is None or node.address is None:
            entry.error = f"{entry.path} is not a readable leaf"
            return
        entry.node = node
        entry.error = None

    def add_paths(self, paths: list[str]) -> list[WatchEntry]:
        """Add paths (structs and arrays expand to their leaves); skips ones already watched.

        Raises ``IntrospectError`` for a path the program does not know, adding nothing.
        """
        leaves: list[str] = []
        for path in paths:
            leaves.extend(self._leaf_paths(path.strip()))
        present = {e.path for e in self.entries}
        added = []
        for path in leaves:
            if path in present:
                continue
            entry = WatchEntry(path)
            self._resolve(entry)
            self.entries.append(entry)
            present.add(path)
            added.append(entry)
        return added

    def _leaf_paths(self, path: str) -> list[str]:
        if not path:
            raise IntrospectError("empty variable path")
        if self.program is None:
            return [path]  # resolved when a program comes
        node = self.program.resolve(path)
        if is_leaf(node):
            return [node.path]
        result = []
        for leaf in self.program.leaves(node):
            result.append(leaf.path)
            if len(result) >= MAX_EXPANDED_LEAVES:
                break
        if not result:
            raise IntrospectError(f"{path} has nothing to watch ({node.type.spell()})")
        return result

    def add_entry(self, entry: WatchEntry) -> None:
        self._resolve(entry)
        self.entries.append(entry)

    def remove(self, ids: set[int]) -> None:
        self.entries = [e for e in self.entries if e.id not in ids]

    def move(self, index: int, new_index: int) -> None:
        if not (0 <= index < len(self.entries) and 0 <= new_index < len(self.entries)):
            raise IndexError(f"cannot move row {index} to {new_index}")
        entry = self.entries.pop(index)
        self.entries.insert(new_index, entry)

    def reset_extremes(self) -> None:
        for entry in self.entries:
            entry.reset_extremes()

    def by_id(self, entry_id: int) -> WatchEntry | None:
        return next((e for e in self.entries if e.id == entry_id), None)

    # ----- refresh -----
    def plan(self, session: Session) -> ReadPlan | None:
        """One read for every resolved entry, neighbours merged by the shared read planner."""
        ids, wants = [], []
        for entry in self.entries:
            if entry.node is None or entry.node.address is None:
                continue
            length = read_length(entry.node)
            if not length:
                continue
            ids.append(entry.id)
            wants.append(planner.Want(entry.id, entry.node.address + session.bias, length))
        if not ids:
            return None
        max_payload, address_size = target_calls.read_limits(session.target)
        layout = planner.plan_reads(wants, max_payload, address_size)
        return ReadPlan(ids, layout.ranges, layout)

    def apply(self, session: Session, plan: ReadPlan, data: list[bytes]) -> list[int]:
        """Decode a refresh's results; returns the ids of entries whose value changed."""
        changed = []
        for entry_id, raw in zip(plan.ids, plan.entry_bytes(data), strict=True):
            entry = self.by_id(entry_id)
            if entry is None or entry.node is None:
                continue  # removed while the read was in flight
            try:
                value = decode_leaf(session.codec, entry.node, raw)
            except (ValueError, IndexError) as exc:
                entry.error = f"cannot decode: {exc}"
                continue
            entry.changed = entry.value is not None and value != entry.value
            if entry.changed:
                changed.append(entry.id)
            entry.value = value
            entry.error = None
            self.refresh_text(entry, session)
            number = numeric(value)
            if number is not None:
                number = number * entry.scale + entry.offset
                entry.minimum = number if entry.minimum is None else min(entry.minimum, number)
                entry.maximum = number if entry.maximum is None else max(entry.maximum, number)
        return changed

    def refresh_text(self, entry: WatchEntry, session: Session) -> None:
        if entry.node is None or entry.value is None:
            entry.text = ""
            return
        entry.text = format_leaf(
            session.codec, entry.node, entry.value, entry.fmt, entry.scale, entry.offset
        )

    # ----- persistence -----
    def settings(self) -> list[dict[str, Any]]:
        return [entry.settings() for entry in self.entries]

    def restore(self, items: list[dict[str, Any]]) -> None:
        """Replace the entries by saved ones; ``ValueError`` (nothing changed) if one is bad."""
        entries = [entry_from_settings(item) for item in items]
        self.entries = []
        for entry in entries:
            self.add_entry(entry)
