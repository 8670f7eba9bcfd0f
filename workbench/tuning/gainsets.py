"""Named gain sets: parameter name → value, saved as JSON files, loaded back and compared.

A gain set is what the panel, the experiments and the auto-tuner exchange: the values of the
tunable parameters of some controllers under a name, with a free-text note (where it came
from: "auto-tuned, budget 60, seed 0"). ``GainSetStore`` keeps one file per set in a folder
(by default the user's data folder), so sets survive sessions and can be shared. Reading a
damaged or foreign file raises ``GainSetError`` with the file name; nothing is overwritten.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

FORMAT = "workbench-gain-set"


class GainSetError(ValueError):
    """A gain set that cannot be read or written as given."""


@dataclass
class GainSet:
    name: str
    values: dict[str, float]
    note: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        return {"format": FORMAT, "name": self.name, "note": self.note,
                "values": dict(sorted(self.values.items())), "metadata": self.metadata}

    @classmethod
    def from_json(cls, document: Any, source: str = "gain set") -> GainSet:
        if not isinstance(document, dict) or document.get("format") != FORMAT:
            raise GainSetError(f"{source}: not a gain set (no \"format\": \"{FORMAT}\")")
        values = document.get("values")
        if not isinstance(values, dict) or not values:
            raise GainSetError(f"{source}: \"values\" must map parameter names to numbers")
        clean: dict[str, float] = {}
        for name, value in values.items():
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not math.isfinite(value):
                raise GainSetError(f"{source}: {name} = {value!r} is not a finite number")
            clean[str(name)] = float(value)
        name = document.get("name")
        if not isinstance(name, str) or not name.strip():
            raise GainSetError(f"{source}: a gain set needs a name")
        metadata = document.get("metadata", {})
        return cls(name, clean, str(document.get("note", "")),
                   metadata if isinstance(metadata, dict) else {})


def save(gain_set: GainSet, path: str | Path) -> None:
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        tmp.write_text(json.dumps(gain_set.as_json(), indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, path)  # a crash mid-write never leaves half a file under the name
    except OSError as exc:
        raise GainSetError(f"cannot write {path}: {exc.strerror or exc}") from exc


def load(path: str | Path) -> GainSet:
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GainSetError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise GainSetError(f"{path}: not JSON ({exc})") from exc
    return GainSet.from_json(document, str(path))


def default_folder() -> Path:
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "firmware-workbench" / "gain-sets"


class GainSetStore:
    """One JSON file per named set in ``folder``."""

    def __init__(self, folder: str | Path | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_folder()

    def path_for(self, name: str) -> Path:
        slug = re.sub(r"[^A-Za-z0-9._-]+", "_", name.strip()).strip("._") or "gains"
        return self.folder / f"{slug}.json"

    def save(self, gain_set: GainSet) -> Path:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise GainSetError(f"cannot create {self.folder}: {exc.strerror or exc}") from exc
        path = self.path_for(gain_set.name)
        save(gain_set, path)
        return path

    def names(self) -> list[str]:
        """Names of the readable sets (damaged files are left alone and not listed)."""
        out = []
        for path in sorted(self.folder.glob("*.json")) if self.folder.is_dir() else []:
            try:
                out.append(load(path).name)
            except GainSetError:
                continue
        return out

    def load(self, name: str) -> GainSet:
        path = self.path_for(name)
        if not path.is_file():
            raise GainSetError(f"no gain set named {name!r} in {self.folder}")
        return load(path)

    def delete(self, name: str) -> None:
        try:
            self.path_for(name).unlink()
        except FileNotFoundError:
            raise GainSetError(f"no gain set named {name!r}") from None


@dataclass(frozen=True)
class Difference:
    name: str
    values: tuple[float | None, ...]  # one per compared set, None where a set lacks it
    tolerance: float = 0.0  # relative: values this close count as equal

    def same(self, a: float | None, b: float | None) -> bool:
        if a is None or b is None:
            return a is b
        return abs(a - b) <= self.tolerance * max(abs(a), abs(b))

    @property
    def differs(self) -> bool:
        return any(not self.same(self.values[0], v) for v in self.values[1:])

    def differs_at(self, column: int) -> bool:
        """Whether column ``column`` differs from the first (the reference) column."""
        return not self.same(self.values[0], self.values[column])


def compare(sets: Sequence[GainSet], tolerance: float = 0.0) -> list[Difference]:
    """Row per parameter in any of ``sets``, sorted by name."""
    names = sorted({n for s in sets for n in s.values})
    return [Difference(n, tuple(s.values.get(n) for s in sets), tolerance) for n in names]


#: The target stores gains as float32: a set saved from it and read back agrees to ~6e-8.
FLOAT32_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Comparison:
    """Gain sets side by side: one column per set (the first is the reference)."""

    columns: tuple[str, ...]
    rows: tuple[Difference, ...]

    @property
    def differing(self) -> list[Difference]:
        return [r for r in self.rows if r.differs]

    def as_text(self) -> str:
        """A plain table, differing rows marked with ``*``."""
        width = max([len("parameter"), *(len(r.name) for r in self.rows)])
        cells = [f"{c[:12]:>12}" for c in self.columns]
        lines = [f"  {'parameter':<{width}} " + " ".join(cells)]
        for r in self.rows:
            values = " ".join("           –" if v is None else f"{v:12.6g}" for v in r.values)
            lines.append(f"{'*' if r.differs else ' '} {r.name:<{width}} {values}")
        return "\n".join(lines)


def compare_sets(sets: Sequence[GainSet], current: Mapping[str, float] | None = None, *,
                 current_label: str = "target now",
                 tolerance: float = FLOAT32_TOLERANCE) -> Comparison:
    """``sets`` (and the target's ``current`` values, as the last column) side by side; rows
    are every parameter any saved set has (all of ``current``'s when no set is given)."""
    columns = [s.name for s in sets]
    tables: list[Mapping[str, float]] = [s.values for s in sets]
    if current is not None:
        columns.append(current_label)
        tables.append(current)
    names = sorted({n for s in sets for n in s.values} if sets else set(current or {}))
    rows = tuple(Difference(n, tuple(t.get(n) for t in tables), tolerance) for n in names)
    return Comparison(tuple(columns), rows)


def restrict(values: Mapping[str, float], names: Sequence[str]) -> dict[str, float]:
    return {n: float(values[n]) for n in names if n in values}
