"""The read planner: merging neighbours, splitting at the payload limit, slicing results back."""

from __future__ import annotations

import pytest

from workbench.acquire.planner import Want, plan_reads, plan_stream


class FakeMemory:
    """read_many over a bytearray at base address 0x1000, counting requests."""

    def __init__(self, size: int = 8192) -> None:
        self.data = bytearray((i * 7) & 0xFF for i in range(size))
        self.calls: list[list[tuple[int, int]]] = []

    def read_many(self, ranges):
        self.calls.append(list(ranges))
        return [bytes(self.data[a - 0x1000 : a - 0x1000 + n]) for a, n in ranges]


def test_neighbours_merge_into_one_range_and_slice_back() -> None:
    wants = [Want("b", 0x1004, 4), Want("a", 0x1000, 4), Want("c", 0x1010, 2)]
    plan = plan_reads(wants, max_payload=1024, address_size=8)
    # a and b touch; c is 8 bytes on: less than an entry (8 + 2), so it is merged too.
    assert plan.ranges == [(0x1000, 0x12)]
    assert plan.requests == 1
    memory = FakeMemory()
    values = plan.read(memory)
    for want in wants:
        start = want.address - 0x1000
        assert values[want.key] == bytes(memory.data[start : start + want.length])
    assert len(memory.calls) == 1


def test_far_apart_variables_stay_separate_ranges_in_one_request() -> None:
    wants = [Want(i, 0x1000 + 100 * i, 4) for i in range(32)]
    plan = plan_reads(wants, max_payload=1024, address_size=4)
    assert len(plan.ranges) == 32
    assert plan.requests == 1  # 32 entries of 6 bytes and 128 reply bytes fit one READ_MANY
    assert plan.bytes_read == 128


def test_overlapping_and_contained_wants_share_bytes() -> None:
    wants = [Want("word", 0x1000, 4), Want("bitfield-byte", 0x1001, 1), Want("x", 0x1002, 4)]
    plan = plan_reads(wants, 1024, 4)
    assert plan.ranges == [(0x1000, 6)]
    memory = FakeMemory()
    out = plan.read(memory)
    assert out["bitfield-byte"] == bytes([memory.data[1]])


def test_split_at_the_payload_limit() -> None:
    # 128-byte payload: the reply room is 126 bytes, a request holds (128 - 1) // 6 = 21 entries.
    wants = [Want(i, 0x1000 + 64 * i, 16) for i in range(30)]
    plan = plan_reads(wants, max_payload=128, address_size=4)
    assert len(plan.ranges) == 30
    for batch in plan.batches:
        assert 1 + 6 * len(batch) <= 128
        assert sum(plan.ranges[i][1] for i in batch) <= 126
    assert [len(b) for b in plan.batches] == [7, 7, 7, 7, 2]  # 7 × 16 = 112 ≤ 126 < 128
    memory = FakeMemory()
    values = plan.read(memory)
    assert len(memory.calls) == len(plan.batches)
    assert values[29] == bytes(memory.data[64 * 29 : 64 * 29 + 16])


def test_merged_range_never_outgrows_one_reply() -> None:
    wants = [Want(i, 0x1000 + 4 * i, 4) for i in range(100)]  # 400 contiguous bytes
    plan = plan_reads(wants, max_payload=128, address_size=4)
    assert all(length <= 126 for _, length in plan.ranges)
    assert sum(length for _, length in plan.ranges) == 400
    memory = FakeMemory()
    values = plan.read(memory)
    assert values[99] == bytes(memory.data[396:400])


def test_entry_count_limit_of_read_many() -> None:
    wants = [Want(i, 0x1000 + 20 * i, 1) for i in range(300)]
    plan = plan_reads(wants, max_payload=4096, address_size=4)
    assert max(len(b) for b in plan.batches) <= 255


def test_bad_wants_are_refused() -> None:
    with pytest.raises(ValueError, match="positive"):
        plan_reads([Want("x", 0x1000, 0)], 1024, 4)
    with pytest.raises(ValueError, match="twice"):
        plan_reads([Want("x", 0x1000, 4), Want("x", 0x1008, 4)], 1024, 4)


def test_stream_plan_merges_only_adjacent_until_the_range_limit() -> None:
    wants = [Want(i, 0x1000 + 8 * i, 4) for i in range(10)]  # gaps of 4 bytes
    plan = plan_stream(wants, max_ranges=32, max_sample=1000)
    assert len(plan.ranges) == 10  # gap bytes would cost on every sample
    tight = plan_stream(wants, max_ranges=3, max_sample=1000)
    assert len(tight.ranges) == 3
    assert sum(n for _, n in tight.ranges) == 10 * 4 + 7 * 4
    with pytest.raises(ValueError, match="exceeds"):
        plan_stream(wants, max_ranges=1, max_sample=40)
