"""Bounded chunks over slots: how the arrays that grow with N x samples (x L) are kept to a fixed size.

Every computation that is independent per slot (a slot's gains, its compass search, its P2 data)
runs on at most ``chunk`` slots at a time, so its temporaries are O(chunk) instead of O(N).
Chunk boundaries are multiples of :data:`SLOT_BLOCK` slots: a matrix product over a block of slots
(points x L) @ (L x slots) then gives the same numbers as over all slots at once (BLAS applies
the same kernels to the same columns; a chunk that ended on an odd column would not, measured with
OpenBLAS), and any two chunk sizes give identical results.
"""

from __future__ import annotations

SLOT_BLOCK = 64                          # chunk boundaries lie on multiples of this many slots
CHUNK_BUDGET_BYTES = 256 * 2**20         # default memory of one chunk's temporaries


def chunk_size(bytes_per_slot: float, chunk_slots: int | None = None, budget_bytes: float = CHUNK_BUDGET_BYTES) -> int:
    """Slots per chunk: ``chunk_slots`` if given (rounded down to a multiple of SLOT_BLOCK, at least
    one block), else as many whole blocks as fit ``budget_bytes`` at ``bytes_per_slot`` (at least one)."""
    if chunk_slots is None:
        blocks = int(budget_bytes // max(SLOT_BLOCK * float(bytes_per_slot), 1.0))
    else:
        blocks = int(chunk_slots) // SLOT_BLOCK
    return SLOT_BLOCK * max(blocks, 1)


def slot_chunks(n_slots: int, chunk: int) -> list[slice]:
    """Consecutive slices of at most ``chunk`` slots covering range(n_slots)."""
    return [slice(start, min(start + chunk, n_slots)) for start in range(0, n_slots, chunk)]
