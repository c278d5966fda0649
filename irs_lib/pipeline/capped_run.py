"""``solve --max-memory-gb``: a design run in a child process whose memory is capped
(:func:`irs_lib.pipeline.resources.memory_limit`), so that a run that needs more stops with one line
naming it instead of taking the machine's memory; the caller's process is never capped."""

from __future__ import annotations

import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from threadpoolctl import threadpool_limits

from irs_lib.config.schema import Params
from irs_lib.core.errors import MemoryLimitError
from irs_lib.design.schemes import SchemeRun, run_scheme
from irs_lib.pipeline.resources import PeakMemory, hit_memory_limit, memory_event, memory_limit


def _capped_child(params: Params, gb: float) -> tuple[SchemeRun, dict]:
    threadpool_limits(1)
    peak = PeakMemory().start()
    with memory_limit(gb):
        run = run_scheme(params, progress=False)
    return run, peak.record()


def run_scheme_capped(params: Params, gb: float) -> tuple[SchemeRun, dict]:
    """``run_scheme(params)`` in a fresh spawned process capped at ``gb`` GiB (:func:`memory_limit`), and its
    peak memory (:meth:`PeakMemory.record`); the caller's process is never capped.

    Raises MemoryLimitError naming the run when it needs more: a MemoryError, a refused allocation
    Algorithm 2 absorbed (:func:`memory_event`) or the process ended by a library that could not allocate
    (measured at a 0.01 GB cap on the smoke profile: a segmentation fault)."""
    def too_small(detail: str) -> MemoryLimitError:
        return MemoryLimitError(f"{params.name}: needs more memory than --max-memory-gb {gb:g} allows ({detail})")

    with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as pool:
        try:
            run, peak = pool.submit(_capped_child, params, gb).result()
        except BrokenProcessPool:
            raise too_small("its process was ended by a library that could not allocate") from None
        except Exception as exc:
            if hit_memory_limit(exc):
                raise too_small(f"{type(exc).__name__}: {exc}") from None
            raise
    event = memory_event(run.result.events)
    if event:
        raise too_small(event)
    return run, peak
