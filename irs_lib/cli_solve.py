"""The ``solve`` command: design with a scheme, evaluate, write the solution directory."""

from __future__ import annotations

import json
import time
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("solve", help="run the design (Algorithm 2 or a benchmark scheme) and write a solution directory")
    p.add_argument("params", help="parameter file (YAML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a parameter (validated like the file); repeatable")
    p.add_argument("--out", required=True, help="solution directory to write")
    p.add_argument("--no-rrd", action="store_true", help="do not write the rerun recording run.rrd")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("sweep", help="compute (or reuse) every point of a figure's sweep and write its summary CSV")
    p.add_argument("params", help="parameter file with a sweep section")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE")
    p.add_argument("--out", required=True, help="directory of the points (one sub-directory each)")
    p.add_argument("--summary", required=True, help="summary CSV to write")
    p.add_argument("--base", default=None, help="profile to put under the sweep file instead of its own 'extends' (e.g. params/smoke.yaml)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address (tcp://host:port); default from $IRS_LIB_DASK_SCHEDULER, else local processes")
    p.add_argument("--no-rrd", action="store_true", help="do not write run.rrd recordings")
    p.add_argument("--min-distance-csv", default=None,
                   help="also re-evaluate each point for sweep.min_irs_distance_m and write this CSV")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("report", help="write the self-contained HTML report from the result files")
    p.add_argument("--results", default="results")
    p.add_argument("--figures", default="reports/figures")
    p.add_argument("--params", default="params")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_report)


def write_run(out_dir, run, wall_s: float, rrd: bool = True) -> Path:
    """Write solution.npz, config.json, history.csv, timing.json, run.rrd (optional) and, last, metrics.json."""
    import pandas as pd

    from . import atomic
    from .solution import METRICS_FILE, save_solution

    out = Path(out_dir)
    atomic.remove_stale_temporaries(out)
    (out / METRICS_FILE).unlink(missing_ok=True)        # the directory is complete only once metrics.json is back
    save_solution(out, run.result.solution, run.params, run.system)
    hist = pd.DataFrame(run.result.history)
    atomic.write_text(out / "history.csv", hist.drop(columns=[c for c in hist.columns if c.startswith("time_")]).to_csv(index=False, float_format="%.12g"))
    timing = {"wall_s": wall_s, "per_iteration": hist[["iteration"] + [c for c in hist.columns if c.startswith("time_")]].to_dict("records")}
    atomic.write_json(out / "timing.json", timing)
    if rrd:
        from .recording import record_run

        record_run(out / "run.rrd", run)
    atomic.write_json(out / METRICS_FILE, run.metrics())
    return out


def cmd_solve(args) -> int:
    from .params import load_params
    from .schemes import run_scheme

    params = load_params(args.params, args.overrides)     # validated before any work or output
    t0 = time.perf_counter()
    run = run_scheme(params, progress=not args.quiet)
    wall = time.perf_counter() - t0
    write_run(args.out, run, wall, rrd=not args.no_rrd)
    m = run.metrics()
    print(
        f"{params.name} {m['scheme']}: per-slot worst {m['rate_per_slot_worst_bps_hz']:.4f}, static worst "
        f"{m['rate_static_worst_bps_hz']:.4f}, nominal {m['rate_nominal_bps_hz']:.4f}, MC mean {m['rate_mc_mean_bps_hz']:.4f} "
        f"bit/s/Hz; {m['ao_iterations']} iterations, {wall:.1f} s, status {m['status']} -> {args.out}"
    )
    return 0


def cmd_sweep(args) -> int:
    import pandas as pd

    from . import atomic
    from .params import load_params
    from .sweeps import last_run_counts, reevaluate_min_distance, run_sweep, write_summary

    params = load_params(args.params, args.overrides, base=args.base)
    t0 = time.perf_counter()
    rows = run_sweep(params, args.out, workers=args.workers, scheduler=args.scheduler, rrd=not args.no_rrd)
    write_summary(rows, args.summary)
    if args.min_distance_csv:
        extra = reevaluate_min_distance(params, args.out)
        atomic.write_text(args.min_distance_csv, pd.DataFrame(extra).to_csv(index=False, float_format="%.12g"))
    failed = [r["point"] for r in rows if r.get("status") == "failed"]
    print(f"{params.name}: {len(rows)} points ({last_run_counts['computed']} computed, {last_run_counts['reused']} reused; "
          f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''}), {time.perf_counter() - t0:.1f} s -> {args.summary}")
    return 0


def cmd_report(args) -> int:
    from .report import write_report

    path = write_report(args.results, args.figures, args.out, args.params)
    print(f"report -> {path}")
    return 0
