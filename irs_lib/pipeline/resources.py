"""The memory of one run (a sweep point, a ``solve``): its peak, measured per run, and a limit.

Peak: :class:`PeakMemory` resets the process's resident high-water mark when the run starts (Linux:
writing ``5`` to ``/proc/self/clear_refs`` resets ``VmHWM`` to the current resident size) and reads
``VmHWM`` from ``/proc/self/status`` when it ends, so a worker that runs many points reports each
point's own peak, not its lifetime's. The peak includes what the process held before the run (the
interpreter and the libraries, about 0.23 GB here). Where the reset is not available the lifetime peak
(``getrusage``) is reported and ``peak_rss_scope`` says so. Before the reset, :func:`release_heap` gives
the memory that earlier runs freed back to the system (glibc keeps freed heap pages otherwise), so that
one point's peak is not another's leftovers and a long-lived worker's resident size stays flat
(``python -m benchmarks.soak``).

Limit: :func:`memory_limit` caps the address space the run may add beyond what the process holds when it
starts (``RLIMIT_AS``, soft limit: the process's ``VmSize`` plus the limit), so that an allocation past
it raises MemoryError instead of taking the machine's memory, and lifts the cap when the run ends. Two
libraries allocate lazily in a way that does not survive a cap: OpenBLAS (numpy's and scipy's) retries
its 32 MB work buffer and then exits or spins, so both are warmed before the cap is set; a Rust library
(Clarabel) that cannot allocate aborts the process, which the sweep then sees as a lost worker and
retries a bounded number of times (:mod:`irs_lib.pipeline.sweeps`). The cap is per process: one run
at a time per process (Dask workers with ``--nthreads 1``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import gc
import re
import resource
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import scipy.linalg.blas

from irs_lib.core.errors import ConfigError
from irs_lib.pipeline.limits import check_memory_limit

GIB = 2**30
_STATUS = Path("/proc/self/status")
_CLEAR_REFS = Path("/proc/self/clear_refs")
_capped = threading.Lock()          # one capped run at a time in a process: the cap is the process's


def _status_bytes(field: str) -> int | None:
    """A field of /proc/self/status in bytes (VmHWM, VmRSS, VmSize), or None where it does not exist."""
    try:
        m = re.search(rf"^{field}:\s+(\d+) kB", _STATUS.read_text(), re.MULTILINE)
    except OSError:
        return None
    return int(m.group(1)) * 1024 if m else None


def _glibc_malloc_trim():
    """glibc's ``malloc_trim``, or None where the C library is not glibc (musl, macOS)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return libc.malloc_trim
    except (OSError, AttributeError):
        return None


_MALLOC_TRIM = _glibc_malloc_trim()


_frozen = False                     # this process has moved its start-up objects out of the collections


def release_heap() -> None:
    """Collect Python's garbage and return the C heap's free pages to the system (glibc ``malloc_trim(0)``;
    elsewhere only the collection). The branch-and-bound searches allocate and free hundreds of MB of box
    arrays per run; glibc keeps most of it resident, so without this a worker's resident size ratchets up
    with the largest run it has seen.

    The first call in a process then freezes what survived (``gc.freeze``): the imported libraries' objects,
    about 180,000, which every later full collection would otherwise walk again for nothing (a collection
    took 0.06-0.13 s per run, most of a smoke point's time besides its solves). A forked worker inherits
    the frozen set and the flag. Later runs' cyclic garbage is collected as before."""
    global _frozen
    gc.collect()
    if not _frozen:
        gc.freeze()
        _frozen = True
    if _MALLOC_TRIM is not None:
        _MALLOC_TRIM(0)


class PeakMemory:
    """The peak resident memory of the process from :meth:`start` to :meth:`gb` (see the module)."""

    def __init__(self) -> None:
        self.scope = "process lifetime"

    def start(self) -> PeakMemory:
        """Release the heap (:func:`release_heap`), then reset the high-water mark."""
        release_heap()
        try:
            _CLEAR_REFS.write_text("5")
            self.scope = "run" if _status_bytes("VmHWM") is not None else "process lifetime"
        except OSError:
            self.scope = "process lifetime"
        return self

    def gb(self) -> float:
        """Peak resident memory since :meth:`start`, GiB."""
        hwm = _status_bytes("VmHWM") if self.scope == "run" else None
        if hwm is None:
            return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / GIB     # ru_maxrss: kB on Linux
        return hwm / GIB

    def record(self) -> dict:
        """The entries of timing.json: ``peak_rss_gb`` and ``peak_rss_scope`` ("run" or "process lifetime")."""
        return {"peak_rss_gb": self.gb(), "peak_rss_scope": self.scope}


def _warm_blas() -> None:
    """Allocate numpy's and scipy's OpenBLAS work buffers now, before a cap (they are kept for reuse)."""
    a = np.ones((256, 256))
    _ = a @ a
    scipy.linalg.blas.dgemm(1.0, a, a)


@contextmanager
def memory_limit(gb: float | None) -> Iterator[None]:
    """While the block runs, the process may grow its address space by at most ``gb`` GiB (None: no cap).

    Raises ConfigError when another capped run is already active in this process (the cap is per
    process) or when the limit is not a positive number."""
    gb = check_memory_limit(gb)
    if gb is None:
        yield
        return
    if not _capped.acquire(blocking=False):
        raise ConfigError("--max-memory-gb: another run is active in this process and the cap is per process; "
                          "run one point per process (dask worker --nthreads 1)")
    try:
        _warm_blas()
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        size = _status_bytes("VmSize")
        if size is None:
            raise ConfigError("--max-memory-gb: the process's address space is unknown here (Linux /proc needed)")
        cap = size + int(gb * GIB)
        if hard != resource.RLIM_INFINITY:
            cap = min(cap, hard)
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
        try:
            yield
        finally:
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    finally:
        _capped.release()


# how the libraries here report an allocation refused under the cap, besides MemoryError: an OSError
# ENOMEM or EAGAIN (a thread's stack), or a Rust library's text of the same (rerun: "Failed to spawn
# background thread ...: Resource temporarily unavailable (os error 11)", measured)
_REFUSED = ("os error 11)", "os error 12)", "Cannot allocate memory", "Resource temporarily unavailable")


def _refused(text: str) -> bool:
    return "MemoryError" in text or any(t in text for t in _REFUSED)


def hit_memory_limit(exc: BaseException) -> bool:
    """Whether a capped run's exception is its cap: MemoryError, or an allocation refused (_REFUSED)."""
    if isinstance(exc, MemoryError) or (isinstance(exc, OSError) and exc.errno in (errno.ENOMEM, errno.EAGAIN)):
        return True
    return _refused(f"{type(exc).__name__}: {exc}")


def memory_event(events: list[str]) -> str | None:
    """The first event of Algorithm 2 that is a refused allocation: a failed sub-problem keeps the previous
    iterate (docs/algorithm2.md), so under a cap such a design would depend on the cap; None if none."""
    return next((e for e in events if _refused(e)), None)
