"""release_heap gives freed C-heap pages back to the system: a worker's resident size does not keep the
largest run it has seen (the soak, benchmarks/soak.py, measures that over 200 solves)."""

import gc
import re
from pathlib import Path

import pytest

from irs_lib.pipeline import resources

MB = 2**20


def _rss_mb() -> float:
    return int(re.search(r"^VmRSS:\s+(\d+) kB", Path("/proc/self/status").read_text(), re.MULTILINE).group(1)) / 1024


@pytest.mark.skipif(resources._MALLOC_TRIM is None or not Path("/proc/self/status").is_file(),
                    reason="needs glibc's malloc_trim and /proc")
def test_released_heap_leaves_the_resident_set():
    """200 MB in 64 kB blocks (below glibc's mmap threshold, so on the heap), every 50th kept: after the rest
    is freed and collected the pages stay resident; after release_heap at least 150 MB of them are gone."""
    blocks = [bytearray(b"\x01") * (64 * 1024) for _ in range(3200)]
    kept = blocks[::50]                      # live blocks spread over the heap: it cannot just shrink its top
    del blocks
    gc.collect()
    before = _rss_mb()
    resources.release_heap()
    after = _rss_mb()
    assert len(kept) == 64
    assert before - after >= 150, (before, after)


def test_each_run_starts_from_a_released_heap(monkeypatch):
    calls = []
    monkeypatch.setattr(resources, "release_heap", lambda: calls.append(1))
    resources.PeakMemory().start()
    assert calls == [1]


def test_the_start_up_objects_are_frozen_and_later_cycles_still_collected():
    """After release_heap the objects alive at its first call are out of the collections (frozen), and a
    reference cycle made afterwards is still freed by the next release_heap."""
    import weakref

    resources.release_heap()
    assert gc.get_freeze_count() > 0

    class Node:
        pass

    a, b = Node(), Node()
    a.other, b.other = b, a                    # a cycle: only the collector frees it
    alive = weakref.ref(a)
    del a, b
    resources.release_heap()
    assert alive() is None
