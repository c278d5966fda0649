"""Command line: ``python -m irs_lib <command> ...``.

Commands
- ``baseline PARAMS --out DIR``: write the reference solution and its metrics;
- ``solve PARAMS --out DIR``: run the design (Algorithm 2 or a benchmark scheme), write a run directory;
  ``--spawn [--bind ADDR]`` (start a rerun viewer, on 127.0.0.1 unless ``--bind`` says otherwise) or
  ``--connect [URL]`` (a running one) streams its recording live;
- ``evaluate DIR [--tolerance T]``: recompute the metrics of a solution directory (worst cases certified
  to T bit/s/Hz) and print them as JSON;
- ``worst DIR --slot n``: the certified worst jammer position of one slot, with its bracket;
- ``check DIR``: check every constraint; exit status 1 naming each violation;
- ``sweep PARAMS --out DIR --summary CSV [--metrics JSON]``: compute (or reuse) every point of a figure's
  sweep; ``--metrics`` also writes its certified rates and claim verdicts for ``dvc metrics``;
- ``channel-models --out CSV``: every final design of the figure sweeps under both IRS channel models
  (far field and exact spherical wave), the four rates and the points where they differ by more than 5 %;
- ``report --out HTML``: the self-contained report from the result files;
- ``view DIR [--web] [--bind ADDR]``: open the run's recording ``DIR/run.rrd`` in the rerun viewer of this
  environment (the ``rerun`` executable beside the Python running this); ``--web`` serves the web viewer
  instead (for a machine without a display) and prints its URL. Its servers listen on 127.0.0.1 unless
  ``--bind`` says otherwise. A directory without ``run.rrd`` exits with status 2.
Parameters take ``--set key.path=value`` overrides. Every error a user can cause (bad parameters,
missing or damaged files, an empty admissible region) prints one line and exits with status 2,
without a traceback.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import quote

import pandas as pd
from threadpoolctl import threadpool_limits

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError, IrsLibError, SolutionError
from irs_lib.design.baseline import baseline_solution
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.check import constraint_violations
from irs_lib.evaluation.evaluate import evaluate, slot_worst_case
from irs_lib.io import atomic
from irs_lib.io.recording import DEFAULT_VIEWER_URL, VIEWER_BIND, LiveRecording, viewer_address
from irs_lib.io.run import RECORDING_FILE, write_run
from irs_lib.io.solution import load_solution, save_solution
from irs_lib.model.validity import far_field_validity, validity_warning
from irs_lib.pipeline.channel_model_cache import CHANNEL_MODEL_SWEEPS, channel_model_sweep
from irs_lib.pipeline.report import write_report
from irs_lib.pipeline.resources import PeakMemory, check_memory_limit, run_scheme_capped
from irs_lib.pipeline.sweep_metrics import write_sweep_metrics
from irs_lib.pipeline.sweeps import (
    reevaluate_min_distance,
    run_sweep,
    write_summary,
)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (0.0 < value <= 1.0):
        raise argparse.ArgumentTypeError(f"{text} must lie in (0, 1] bit/s/Hz")
    return value


def _memory_gb(text: str) -> float:
    try:
        return check_memory_limit(float(text))
    except (ValueError, IrsLibError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number of GB") from None


def _add_params_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("params", help="parameter file (YAML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a parameter (validated like the file); repeatable")


def cmd_baseline(args) -> int:
    params = load_params(args.params, args.overrides)
    system = resolve(params)
    sol = baseline_solution(system)
    metrics = {"scheme": "baseline", "status": "ok", **evaluate(sol, system, params.evaluation).metrics(),
               "far_field_validity": far_field_validity(system, sol.uav_m)}
    save_solution(args.out, sol, params, system, metrics)
    print(atomic.to_json_text(metrics), end="")
    return 0


def cmd_evaluate(args) -> int:
    sol, params, system = load_solution(args.dir)
    ev = evaluate(sol, system, params.evaluation, tolerance_bps_hz=args.tolerance)
    print(atomic.to_json_text(ev.metrics()), end="")
    return 0


def cmd_worst(args) -> int:
    sol, params, system = load_solution(args.dir)
    print(atomic.to_json_text(slot_worst_case(sol, system, params.evaluation, args.slot, args.tolerance)), end="")
    return 0


def cmd_check(args) -> int:
    sol, _, system = load_solution(args.dir)
    violations = constraint_violations(sol, system)
    for v in violations:
        print(f"violation: {v}")
    if not violations:
        print(f"{args.dir}: all constraints hold")
    return 1 if violations else 0


def _viewer_url(text: str) -> str:
    try:
        viewer_address(text)
    except IrsLibError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def cmd_solve(args) -> int:
    params = load_params(args.params, args.overrides)     # validated before any work or output
    if args.max_memory_gb is not None and (args.spawn or args.connect):     # refused before anything is opened
        raise ConfigError("--max-memory-gb runs the design in a capped child process, which cannot stream to a "
                          "viewer: drop --spawn/--connect or the limit (view run.rrd afterwards)")
    live = None
    if args.spawn or args.connect:       # stream to a viewer as Algorithm 2 runs; run.rrd from the same stream
        live = LiveRecording(params, resolve(params), args.connect or DEFAULT_VIEWER_URL,
                             None if args.no_rrd else Path(args.out) / RECORDING_FILE, spawn=args.spawn,
                             bind=args.bind)
        print(f"streaming to the rerun viewer at {live.url}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    resources = PeakMemory().start().record       # timing.json: the run's peak memory
    try:
        if args.max_memory_gb is not None:
            run, measured = run_scheme_capped(params, args.max_memory_gb)
            resources = lambda: measured            # noqa: E731 - the capped child's own peak
        else:
            run = run_scheme(params, progress=not args.quiet, on_iteration=None if live is None else live.on_iteration)
        wall = time.perf_counter() - t0
        if live is not None:
            live.finish(run)             # run.rrd in place before write_run writes metrics.json, last
    except BaseException:
        if live is not None:
            live.close()
        raise
    write_run(args.out, run, wall, rrd=not args.no_rrd and live is None, resources=resources)
    m = run.metrics()
    print(
        f"{params.name} {m['scheme']}: per-slot worst {m['rate_per_slot_worst_bps_hz']:.4f}, static worst "
        f"{m['rate_static_worst_bps_hz']:.4f}, nominal {m['rate_nominal_bps_hz']:.4f}, "
        f"MC mean {m['rate_mc_mean_bps_hz']:.4f} "
        f"bit/s/Hz; {m['ao_iterations']} iterations, {wall:.1f} s, status {m['status']} -> {args.out}"
    )
    warning = validity_warning(run.system, m["far_field_validity"])    # one line: a far-field link in the near field
    if warning:
        print(warning, file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    params = load_params(args.params, args.overrides, base=args.base)
    t0 = time.perf_counter()
    run = run_sweep(params, args.out, workers=args.workers, scheduler=args.scheduler, rrd=not args.no_rrd,
                    max_memory_gb=args.max_memory_gb, announce=lambda line: print(line, flush=True))
    rows = run.rows
    write_summary(rows, args.summary)
    if args.metrics:
        write_sweep_metrics(args.metrics, params, args.summary, args.out)
    if args.min_distance_csv:
        extra = reevaluate_min_distance(params, args.out)
        atomic.write_text(args.min_distance_csv, pd.DataFrame(extra).to_csv(index=False, float_format="%.12g"))
    failed = [r["point"] for r in rows if r.get("status") == "failed"]
    damaged, retried = run.damaged, run.retried
    peak = "" if run.peak_rss_gb is None else f", peak memory {run.peak_rss_gb:.2f} GB"
    print(f"{params.name}: {len(rows)} points ({run.computed} computed, {run.reused} reused; "
          f"{len(damaged)} damaged{': ' + ', '.join(damaged) if damaged else ''}; "
          f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''}; "
          f"{len(retried)} retried{': ' + ', '.join(retried) if retried else ''}){peak}, "
          f"{time.perf_counter() - t0:.1f} s -> {args.summary}")
    return 0


def cmd_channel_models(args) -> int:
    t0 = time.perf_counter()
    table = channel_model_sweep(args.results, args.sweeps, args.cache, workers=args.workers)
    atomic.write_text(args.out, table.to_csv(index=False, float_format="%.12g"))
    n = table.attrs
    flagged = table.groupby(["sweep", "point"])["exact_differs"].any() if len(table) else pd.Series(dtype=bool)
    print(f"channel models: {len(flagged)} designs ({n['computed']} computed, {n['reused']} reused), "
          f"{int(flagged.sum())} "
          f"differ by more than 5 % in some rate, {time.perf_counter() - t0:.1f} s -> {args.out}")
    return 0


def cmd_report(args) -> int:
    path = write_report(args.results, args.figures, args.out, args.params, notebooks_dir=args.notebooks)
    print(f"report -> {path}")
    return 0


WEB_VIEWER_PORT = 9090      # rerun's defaults
GRPC_PORT = 9876


def viewer_argv(run_dir, web: bool = False, web_port: int = WEB_VIEWER_PORT, grpc_port: int = GRPC_PORT,
                bind: str = VIEWER_BIND) -> list[str]:
    """The command line that shows ``run_dir/run.rrd``: this environment's ``rerun`` executable on the file,
    with ``web`` plus ``--serve-web`` (a web viewer over HTTP on ``web_port``, fed by a gRPC server on
    ``grpc_port``; no display needed). Its servers listen on ``bind`` only (rerun's ``--bind``: both the
    web viewer and the gRPC server; 127.0.0.1 unless asked). Raises SolutionError when the directory has
    no recording."""
    rrd = Path(run_dir) / RECORDING_FILE
    if not rrd.is_file():
        raise SolutionError(f"{rrd}: no recording here (not a run directory, or it was written with --no-rrd)")
    rerun = Path(sys.executable).parent / "rerun"
    if not rerun.is_file():
        raise IrsLibError(f"{rerun}: the rerun viewer is missing (install the environment from environment.lock)")
    argv = [str(rerun), str(rrd), "--bind", bind]
    if web:
        argv += ["--serve-web", "--web-viewer-port", str(web_port), "--port", str(grpc_port)]
    return argv


def _url_host(bind: str) -> str:
    """The host a browser reaches a server bound to ``bind`` at (a wildcard address: this machine)."""
    return "localhost" if bind in ("0.0.0.0", "::", "") else f"[{bind}]" if ":" in bind else bind


def web_viewer_url(web_port: int = WEB_VIEWER_PORT, grpc_port: int = GRPC_PORT, host: str = "localhost") -> str:
    """The address of the web viewer that ``viewer_argv(..., web=True)`` serves (the page connects to the gRPC port)."""
    return f"http://{host}:{web_port}/?url={quote(f'rerun+http://{host}:{grpc_port}/proxy', safe='')}"


def cmd_view(args) -> int:
    argv = viewer_argv(args.dir, args.web, args.web_port, args.grpc_port, args.bind)
    if args.web:
        host = _url_host(args.bind)
        print(f"web viewer: {web_viewer_url(args.web_port, args.grpc_port, host)} (listening on {args.bind} only)\n"
              f"  from another machine, forward both ports first: ssh -L {args.web_port}:{host}:{args.web_port} "
              f"-L {args.grpc_port}:{host}:{args.grpc_port} THIS_HOST; Ctrl-C stops the server", flush=True)
    try:
        return subprocess.run(argv).returncode
    except KeyboardInterrupt:
        return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m irs_lib", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("baseline", help="write the reference solution (straight line, p_avg, aligned phases)")
    _add_params_args(p)
    p.add_argument("--out", required=True, help="solution directory to write")
    p.set_defaults(func=cmd_baseline)

    p = sub.add_parser("evaluate", help="recompute and print a solution's metrics, worst cases certified (JSON)")
    p.add_argument("dir")
    p.add_argument("--tolerance", type=_positive_float, default=None, metavar="T",
                   help="bracket of the certified worst cases, bit/s/Hz "
                        "(default: the run's evaluation.certify_tolerance_bps_hz)")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("worst", help="the certified worst jammer position of one slot, with its bracket (JSON)")
    p.add_argument("dir")
    p.add_argument("--slot", type=int, required=True, help="slot index, 0-based (0 .. N-1)")
    p.add_argument("--tolerance", type=_positive_float, default=None, metavar="T", help="bracket, bit/s/Hz")
    p.set_defaults(func=cmd_worst)

    p = sub.add_parser("check", help="check every constraint of a solution")
    p.add_argument("dir")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("solve", help="run the design (Algorithm 2 or a benchmark scheme) and write a solution "
                                     "directory")
    _add_params_args(p)
    p.add_argument("--out", required=True, help="solution directory to write")
    p.add_argument("--no-rrd", action="store_true", help="do not write the rerun recording run.rrd")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--max-memory-gb", type=_memory_gb, default=None, metavar="GB",
                   help="memory the design may add beyond a fresh process's own (address space, GiB), in a child "
                        "process; past it the run stops with one line and writes nothing (default: no limit)")
    viewer = p.add_mutually_exclusive_group()
    viewer.add_argument("--spawn", action="store_true",
                        help="start this environment's rerun viewer and stream the recording to it as the run goes")
    viewer.add_argument("--connect", nargs="?", const=DEFAULT_VIEWER_URL, default=None, type=_viewer_url,
                        metavar="URL", help="stream the recording as the run goes to a running rerun viewer or "
                        f"gRPC server (default {DEFAULT_VIEWER_URL})")
    p.add_argument("--bind", default=VIEWER_BIND, metavar="ADDR",
                   help=f"address the viewer that --spawn starts listens on (default {VIEWER_BIND}, this machine only)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("sweep", help="compute (or reuse) every point of a figure's sweep and write its summary CSV")
    _add_params_args(p)
    p.add_argument("--out", required=True, help="directory of the points (one sub-directory each)")
    p.add_argument("--summary", required=True, help="summary CSV to write")
    p.add_argument("--base", default=None, help="profile that takes the place of the root of the sweep file's extends "
                                                "chain, normally paper.yaml (e.g. params/smoke.yaml)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: IRS_LIB_WORKERS, else all cores)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address (tcp://host:port); default from $IRS_LIB_DASK_SCHEDULER, "
                        "else local processes")
    p.add_argument("--no-rrd", action="store_true", help="do not write run.rrd recordings")
    p.add_argument("--max-memory-gb", type=_memory_gb, default=None, metavar="GB",
                   help="memory a point may add beyond its worker's own (address space, GiB); a point past it "
                        "fails with its name (default: no limit)")
    p.add_argument("--min-distance-csv", default=None,
                   help="also re-evaluate each point for sweep.min_irs_distance_m and write this CSV")
    p.add_argument("--metrics", default=None, metavar="JSON",
                   help="also write the sweep's metrics for DVC (certified rates per point, the claims it decides)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("channel-models", help="every final design of the figure sweeps under the far-field and the "
                                              "spherical-wave channel (CSV)")
    p.add_argument("--results", default="results", help="folder of the sweeps' summaries and points")
    p.add_argument("--sweeps", nargs="+", default=list(CHANNEL_MODEL_SWEEPS),
                   help="sweeps whose designs are re-evaluated")
    p.add_argument("--cache", default=None, help="per-point cache folder (default: RESULTS/channel_models)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: IRS_LIB_WORKERS, else all cores)")
    p.add_argument("--out", required=True, help="CSV to write (one row per design and rate)")
    p.set_defaults(func=cmd_channel_models)

    p = sub.add_parser("report", help="write the self-contained HTML report from the result files")
    p.add_argument("--results", default="results")
    p.add_argument("--figures", default="reports/figures")
    p.add_argument("--params", default="params")
    p.add_argument("--notebooks", default=None, help="folder of the executed notebooks the figures link to")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("view", help="open a run's recording (DIR/run.rrd) in the rerun viewer")
    p.add_argument("dir", help="run directory (written by solve, or a Fig. 2 point)")
    p.add_argument("--web", action="store_true", help="serve the web viewer (no display needed) and print its URL")
    p.add_argument("--web-port", type=int, default=WEB_VIEWER_PORT, help="HTTP port of the web viewer (with --web)")
    p.add_argument("--grpc-port", type=int, default=GRPC_PORT,
                   help="port of the gRPC server the web viewer reads from (with --web)")
    p.add_argument("--bind", default=VIEWER_BIND, metavar="ADDR",
                   help=f"address the viewer's servers listen on (default {VIEWER_BIND}, this machine only; "
                        "0.0.0.0 for every interface)")
    p.set_defaults(func=cmd_view)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; errors a user can cause become one line on stderr and exit status 2."""
    threadpool_limits(1)     # one BLAS thread: results do not depend on the core count; sweeps parallelise by process
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except IrsLibError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
