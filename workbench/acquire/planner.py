"""The read planner: wanted variables merged into few contiguous ranges, batched per request.

Reading 32 variables one request each costs 32 round trips and 32 frame overheads; reading
them with one READ_MANY costs one. ``plan_reads`` sorts the wanted ``(key, address, length)``
items, merges those that overlap or lie closer together than a READ_MANY entry costs (the gap
bytes are cheaper than another address and length), never lets a merged range outgrow one
reply, and groups the ranges into batches that each fit one READ_MANY request and reply
(``max_payload``, at most 255 entries). ``plan_stream`` does the same for a stream
configuration, where gap bytes cost on every sample instead of once, so it merges only
adjacent items unless the firmware's range limit forces it to close the smallest gaps.
The plan then slices each key's bytes back out of what the ranges returned; bitfields are
wanted as their containing bytes and decoded on the host by the caller. Used by the watch
list and the plots alike, and free of Qt.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import Protocol

READ_MANY_MAX_ENTRIES = 255
REPLY_HEADER = 2  # REQSEQ and STATUS before a reply's payload


@dataclass(frozen=True)
class Want:
    key: Hashable
    address: int
    length: int


@dataclass(frozen=True)
class Piece:
    """Where one wanted item's bytes lie in the plan: range ``index`` at ``offset``."""

    key: Hashable
    index: int
    offset: int
    length: int


class ManyReader(Protocol):
    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]: ...


@dataclass(frozen=True)
class ReadPlan:
    ranges: list[tuple[int, int]]
    pieces: list[Piece]
    batches: list[list[int]]  # range indices per READ_MANY request

    @property
    def requests(self) -> int:
        return len(self.batches)

    @property
    def bytes_read(self) -> int:
        return sum(length for _, length in self.ranges)

    def split(self, data: Sequence[bytes]) -> dict[Hashable, bytes]:
        """Each key's bytes from the contents of ``ranges`` (in order)."""
        if len(data) != len(self.ranges):
            raise ValueError(f"{len(data)} results for {len(self.ranges)} ranges")
        return {p.key: bytes(data[p.index][p.offset : p.offset + p.length])
                for p in self.pieces}

    def read(self, target: ManyReader) -> dict[Hashable, bytes]:
        """Run the plan: one ``read_many`` per batch; each key's bytes."""
        data: list[bytes] = [b""] * len(self.ranges)
        for batch in self.batches:
            results = target.read_many([self.ranges[i] for i in batch])
            for i, raw in zip(batch, results, strict=True):
                data[i] = raw
        return self.split(data)


def _check(wants: Sequence[Want]) -> list[Want]:
    keys = set()
    for want in wants:
        if want.length <= 0:
            raise ValueError(f"{want.key!r}: length {want.length} must be positive")
        if want.key in keys:
            raise ValueError(f"{want.key!r} is wanted twice")
        keys.add(want.key)
    return sorted(wants, key=lambda w: (w.address, -w.length))


def _merge(wants: list[Want], gap_allowed: int, longest: int) -> list[list[Want]]:
    """Groups of address-sorted wants, each spanning at most ``longest`` bytes."""
    groups: list[list[Want]] = []
    start = end = 0
    for want in wants:
        if groups:
            new_end = max(end, want.address + want.length)
            if want.address - end <= gap_allowed and new_end - start <= longest:
                groups[-1].append(want)
                end = new_end
                continue
        groups.append([want])
        start, end = want.address, want.address + want.length
    return groups


def _layout(groups: list[list[Want]]) -> tuple[list[tuple[int, int]], list[Piece]]:
    ranges, pieces = [], []
    for index, group in enumerate(groups):
        start = group[0].address
        end = max(w.address + w.length for w in group)
        ranges.append((start, end - start))
        pieces.extend(Piece(w.key, index, w.address - start, w.length) for w in group)
    return ranges, pieces


def plan_reads(wants: Sequence[Want], max_payload: int, address_size: int,
               *, merge_gap: int | None = None) -> ReadPlan:
    """Merge and batch ``wants`` for READ_MANY; see the module docstring."""
    entry = address_size + 2
    reply_room = max_payload - REPLY_HEADER
    if reply_room < 1 or 1 + entry > max_payload:
        raise ValueError(f"max_payload {max_payload} is too small for one READ_MANY entry")
    gap = entry if merge_gap is None else merge_gap
    ranges, pieces = _layout(_merge(_check(wants), gap, reply_room))

    batches: list[list[int]] = []
    current: list[int] = []
    used = 0
    for index, (_, length) in enumerate(ranges):
        full = (len(current) == READ_MANY_MAX_ENTRIES
                or 1 + (len(current) + 1) * entry > max_payload
                or used + length > reply_room)
        if current and full:
            batches.append(current)
            current, used = [], 0
        current.append(index)  # a range longer than a reply reads alone (split by the target)
        used += length
    if current:
        batches.append(current)
    return ReadPlan(ranges, pieces, batches)


def plan_stream(wants: Sequence[Want], max_ranges: int, max_sample: int) -> ReadPlan:
    """Ranges for one stream: adjacent items merged, then the smallest gaps closed until at
    most ``max_ranges`` remain. ``ValueError`` if the sample would exceed ``max_sample``."""
    groups = _merge(_check(wants), 0, 1 << 62)
    while len(groups) > max_ranges:
        # Close the smallest gap: its bytes are the cheapest to carry in every sample.
        ends = [max(w.address + w.length for w in g) for g in groups]
        gaps = [groups[i + 1][0].address - ends[i] for i in range(len(groups) - 1)]
        i = min(range(len(gaps)), key=gaps.__getitem__)
        groups[i : i + 2] = [groups[i] + groups[i + 1]]
    ranges, pieces = _layout(groups)
    size = sum(n for _, n in ranges)
    if size > max_sample:
        raise ValueError(f"a sample of {size} bytes exceeds the stream's limit of {max_sample}")
    return ReadPlan(ranges, pieces, [list(range(len(ranges)))])
