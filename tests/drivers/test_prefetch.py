from __future__ import annotations

import pytest

from drivers.prefetch import prefetched


def test_same_items_in_order() -> None:
    assert list(prefetched(range(1000), depth=4)) == list(range(1000))


def test_producer_errors_reach_the_consumer_after_the_good_items() -> None:
    def items():
        yield 1
        yield 2
        raise ValueError("chunk 3 is damaged")

    got = []
    with pytest.raises(ValueError, match="chunk 3"):
        for item in prefetched(items()):
            got.append(item)
    assert got == [1, 2]


def test_stopping_early_does_not_hang() -> None:
    for item in prefetched(iter(range(10**9)), depth=2):
        if item == 5:
            break
