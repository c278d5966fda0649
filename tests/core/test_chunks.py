"""Chunks of slots: sizes on whole blocks, slices that cover every slot once."""

import pytest

from irs_lib.core.chunks import SLOT_BLOCK, chunk_size, slot_chunks


@pytest.mark.parametrize("n", [1, 63, 64, 65, 130, 1000])
@pytest.mark.parametrize("chunk", [SLOT_BLOCK, 3 * SLOT_BLOCK])
def test_chunks_cover_every_slot_once_in_order(n, chunk):
    chunks = slot_chunks(n, chunk)
    covered = [i for sl in chunks for i in range(n)[sl]]
    assert covered == list(range(n))
    assert all(sl.start % SLOT_BLOCK == 0 and sl.stop - sl.start <= chunk for sl in chunks)


def test_chunk_size_is_whole_blocks():
    assert chunk_size(1.0, chunk_slots=200) == 3 * SLOT_BLOCK
    assert chunk_size(1.0, chunk_slots=5) == SLOT_BLOCK                   # at least one block
    assert chunk_size(2**20, budget_bytes=10 * SLOT_BLOCK * 2**20) == 10 * SLOT_BLOCK
    assert chunk_size(2**40) == SLOT_BLOCK
