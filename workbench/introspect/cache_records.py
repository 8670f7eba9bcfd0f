"""Decoders of the cache's entries: JSON data back to the objects ``Program`` keeps.

Each checks the shape it reads and raises ``cache.CacheShapeError`` (through ``cache.expect``)
on anything else, so that a damaged or planted entry is a cache miss, never a wrong listing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from . import cache
from .symbols import Variable

if TYPE_CHECKING:
    from .dwarf_type_index import TypeDefinitions


def decode_listing(data: Any) -> tuple[list[int], list[Variable], dict[str, str]]:
    """The unit offsets, variables and imported names of a cache entry
    (``cache.CacheShapeError`` if malformed)."""
    units = data["units"]
    cache.expect(isinstance(units, list) and all(type(u) is int for u in units), "unit list")
    records = data["variables"]
    cache.expect(isinstance(records, list), "variable list")
    imports = data["imports"]
    cache.expect(isinstance(imports, list), "import list")
    for pair in imports:
        cache.expect(isinstance(pair, list) and len(pair) == 2
                     and all(isinstance(p, str) for p in pair), "import")
    return units, [Variable.from_tuple(record) for record in records], dict(imports)


def decode_summaries(data: Any) -> list[tuple[str, int | None, bool]]:
    cache.expect(isinstance(data, list), "type summaries")
    shapes = _SUMMARY_SHAPES
    cache.expect(all(type(s) is list and tuple(map(type, s)) in shapes for s in data),
                 "type summary")
    return [(spelled, size, read_only) for spelled, size, read_only in data]


_SUMMARY_SHAPES = frozenset({(str, int, bool), (str, type(None), bool)})


def decode_definitions(data: Any) -> TypeDefinitions:
    definitions: TypeDefinitions = {}
    cache.expect(isinstance(data, list), "type definitions")
    for kind, name, entries in data:
        cache.expect(isinstance(kind, str) and isinstance(name, str), "type definition")
        cache.expect(isinstance(entries, list), "type definition entries")
        for offset, size in entries:
            cache.expect(type(offset) is int and (size is None or type(size) is int),
                         "type definition entry")
        definitions[(kind, name)] = [(offset, size) for offset, size in entries]
    return definitions
