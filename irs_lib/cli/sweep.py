"""``python -m irs_lib sweep PARAMS --out DIR --summary CSV [--metrics JSON]``: every point of a figure's sweep
computed (or reused), its summary CSV and, for DVC, its certified rates and claim verdicts."""

from __future__ import annotations

import time

import pandas as pd

from irs_lib.config.loading import load_params
from irs_lib.io import atomic
from irs_lib.pipeline.sweep_metrics import write_sweep_metrics
from irs_lib.pipeline.sweeps import reevaluate_min_distance, run_sweep, write_summary


def run(args) -> int:
    params = load_params(args.params, args.overrides, base=args.base)
    t0 = time.perf_counter()
    sweep = run_sweep(params, args.out, workers=args.workers, scheduler=args.scheduler, rrd=not args.no_rrd,
                      max_memory_gb=args.max_memory_gb, announce=lambda line: print(line, flush=True))
    rows = sweep.rows
    write_summary(rows, args.summary)
    if args.metrics:
        write_sweep_metrics(args.metrics, params, args.summary, args.out)
    if args.min_distance_csv:
        extra = reevaluate_min_distance(params, args.out)
        atomic.write_text(args.min_distance_csv, pd.DataFrame(extra).to_csv(index=False, float_format="%.12g"))
    failed = [r["point"] for r in rows if r.get("status") == "failed"]
    damaged, retried = sweep.damaged, sweep.retried
    peak = "" if sweep.peak_rss_gb is None else f", peak memory {sweep.peak_rss_gb:.2f} GB"
    # computed points whose files another sweep had computed (irs_lib.pipeline.sweeps.point_twin)
    twins = sweep.from_twins
    copied = f"; {len(twins)} copied from other sweeps: {', '.join(twins)}" if twins else ""
    print(f"{params.name}: {len(rows)} points ({sweep.computed} computed, {sweep.reused} reused; "
          f"{len(damaged)} damaged{': ' + ', '.join(damaged) if damaged else ''}; "
          f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''}; "
          f"{len(retried)} retried{': ' + ', '.join(retried) if retried else ''}{copied}){peak}, "
          f"{time.perf_counter() - t0:.1f} s -> {args.summary}")
    return 0
