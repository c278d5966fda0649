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


def write_run(out_dir, run, wall_s: float, rrd: bool = True) -> Path:
    """Write solution.npz, config.json, history.csv, timing.json, run.rrd (optional) and, last, metrics.json."""
    import pandas as pd

    from . import atomic
    from .solution import METRICS_FILE, save_solution

    out = Path(out_dir)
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
