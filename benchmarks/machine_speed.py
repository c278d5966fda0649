"""``python -m benchmarks.machine_speed``: how fast this machine runs Python right now.

The CPU seconds of a fixed pure-Python loop (10^7 additions), three times. A shared machine's speed drifts with
what else runs on its host: on the 2-core machine the README's timings come from, the same loop took 0.52-1.07 s
within three hours, and the test suite's and the pipeline's times moved in proportion. Timings taken at different
speeds are compared only through it; :mod:`benchmarks.reproduce` records it before and after its run."""

from __future__ import annotations

import time

LOOP_STEPS = 10_000_000
# run at module level (names in a dict, as most of a Python program's are), not as a function's fast locals
LOOP = f"total = 0\nfor i in range({LOOP_STEPS}):\n    total += i\n"


def loop_cpu_s(repeats: int = 3) -> list[float]:
    """CPU seconds (``time.process_time``) of each of ``repeats`` runs of the fixed loop."""
    code = compile(LOOP, "<machine_speed>", "exec")
    out = []
    for _ in range(repeats):
        t0 = time.process_time()
        exec(code, {})
        out.append(time.process_time() - t0)
    return out


def describe(times: list[float]) -> str:
    """One line: the loop's CPU seconds, e.g. ``Python loop 0.52-0.54 s (3 runs of 1e+07 additions)``."""
    return f"Python loop {min(times):.2f}-{max(times):.2f} s ({len(times)} runs of {LOOP_STEPS:.0e} additions)"


if __name__ == "__main__":
    print(describe(loop_cpu_s()))
