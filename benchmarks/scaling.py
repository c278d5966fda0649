"""One Algorithm-2 run of the scaling section of ``make bench``, measured part by part; prints one JSON line.

Run as ``python -m benchmarks.scaling KEY.PATH=VALUE ...`` (overrides of ``params/paper.yaml``), one
fresh process per size so that its peak memory is its own. For each part of Algorithm 2 (P1, P2,
P3, the evaluation, the final SDR check: the methods of :class:`irs_lib.design.ao.Designer`) it
records the wall time summed over the run, the number of calls and the peak resident memory while
the part runs (Linux: the peak is reset before each call through ``/proc/self/clear_refs`` and read
from ``VmHWM`` after it). ``baseline_rss_gb`` is the resident memory before the run (interpreter,
libraries, the system), ``peak_rss_gb`` the whole run's peak.
"""

from __future__ import annotations

import json
import re
import sys
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
PARTS = {"P1": "power", "P2": "phases", "P3": "trajectory", "evaluation": "evaluate", "SDR check": "sdr_gap_db"}


def _status_kb(field: str) -> int:
    return int(re.search(rf"{field}:\s+(\d+)", Path("/proc/self/status").read_text()).group(1))


def _reset_peak() -> None:
    """Reset VmHWM to the current resident size (Linux >= 4.0); without it the peaks only grow."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def measure(overrides: list[str]) -> dict:
    """Algorithm 2 at paper settings with ``overrides``: times, calls and peak memory of each part."""
    from irs_lib.config.loading import load_params
    from irs_lib.config.resolve import resolve
    from irs_lib.design.ao import run_design
    from irs_lib.design.schemes import designer_for

    params = load_params(ROOT / "params" / "paper.yaml", overrides)
    system = resolve(params)
    designer, design_system = designer_for(params, system)
    stats = {part: {"s": 0.0, "calls": 0, "peak_kb": 0} for part in PARTS}

    def timed(part, method):
        def call(*args, **kwargs):
            _reset_peak()
            t0 = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                st = stats[part]
                st["s"] += time.perf_counter() - t0
                st["calls"] += 1
                st["peak_kb"] = max(st["peak_kb"], _status_kb("VmHWM"))
        return call

    for part, name in PARTS.items():
        setattr(designer, name, timed(part, getattr(designer, name)))
    baseline = _status_kb("VmRSS")
    t0 = time.perf_counter()
    result = run_design(params, design_system, designer=designer)
    wall = time.perf_counter() - t0
    peak = max([_status_kb("VmHWM")] + [st["peak_kb"] for st in stats.values()])
    return {
        "N": system.n_slots, "L": system.n_elements, "T": len(designer.samples_m),
        "iterations": len(result.history) - 1, "wall_s": wall,
        "time_s": {part: st["s"] for part, st in stats.items()},
        "calls": {part: st["calls"] for part, st in stats.items()},
        "peak_rss_gb": {part: st["peak_kb"] / 2**20 for part, st in stats.items()},
        "baseline_rss_gb": baseline / 2**20, "run_peak_rss_gb": peak / 2**20,
        "objective_bps_hz": float(result.history[-1]["best_objective_bps_hz"]),
    }


def main(argv=None) -> int:
    threadpool_limits(1)
    print(json.dumps(measure(list(sys.argv[1:] if argv is None else argv))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
