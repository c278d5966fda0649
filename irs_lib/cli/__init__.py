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
import importlib
import sys

from threadpoolctl import threadpool_limits

from irs_lib.core.errors import IrsLibError
from irs_lib.io.viewer_address import DEFAULT_VIEWER_URL, GRPC_PORT, VIEWER_BIND, WEB_VIEWER_PORT, viewer_address
from irs_lib.pipeline.limits import check_memory_limit

# command -> the module that runs it (its ``run(args) -> int``), imported when the command runs, so that a
# command loads only its own code (``evaluate`` no convex solver, ``report`` no rerun). The import graph of
# the tests reads this table (tests/helpers/imports.py): each module is an edge of this package, and each
# DVC stage's code is the closure of its own command's module.
COMMANDS = {
    "baseline": "irs_lib.cli.baseline",
    "evaluate": "irs_lib.cli.evaluate",
    "worst": "irs_lib.cli.worst",
    "check": "irs_lib.cli.check",
    "solve": "irs_lib.cli.solve",
    "sweep": "irs_lib.cli.sweep",
    "channel-models": "irs_lib.cli.channel_models",
    "report": "irs_lib.cli.report",
    "view": "irs_lib.cli.view",
}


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


def _viewer_url(text: str) -> str:
    try:
        viewer_address(text)
    except IrsLibError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m irs_lib", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("baseline", help="write the reference solution (straight line, p_avg, aligned phases)")
    _add_params_args(p)
    p.add_argument("--out", required=True, help="solution directory to write")

    p = sub.add_parser("evaluate", help="recompute and print a solution's metrics, worst cases certified (JSON)")
    p.add_argument("dir")
    p.add_argument("--tolerance", type=_positive_float, default=None, metavar="T",
                   help="bracket of the certified worst cases, bit/s/Hz "
                        "(default: the run's evaluation.certify_tolerance_bps_hz)")

    p = sub.add_parser("worst", help="the certified worst jammer position of one slot, with its bracket (JSON)")
    p.add_argument("dir")
    p.add_argument("--slot", type=int, required=True, help="slot index, 0-based (0 .. N-1)")
    p.add_argument("--tolerance", type=_positive_float, default=None, metavar="T", help="bracket, bit/s/Hz")

    p = sub.add_parser("check", help="check every constraint of a solution")
    p.add_argument("dir")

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

    p = sub.add_parser("channel-models", help="every final design of the figure sweeps under the far-field and the "
                                              "spherical-wave channel (CSV)")
    p.add_argument("--results", default="results", help="folder of the sweeps' summaries and points")
    p.add_argument("--sweeps", nargs="+", default=None,
                   help="sweeps whose designs are re-evaluated (default: the figure sweeps, "
                        "irs_lib.pipeline.channel_model_cache.CHANNEL_MODEL_SWEEPS)")
    p.add_argument("--cache", default=None, help="per-point cache folder (default: RESULTS/channel_models)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: IRS_LIB_WORKERS, else all cores)")
    p.add_argument("--out", required=True, help="CSV to write (one row per design and rate)")

    p = sub.add_parser("report", help="write the self-contained HTML report from the result files")
    p.add_argument("--results", default="results")
    p.add_argument("--figures", default="reports/figures")
    p.add_argument("--params", default="params")
    p.add_argument("--notebooks", default=None, help="folder of the executed notebooks the figures link to")
    p.add_argument("--out", required=True)

    p = sub.add_parser("view", help="open a run's recording (DIR/run.rrd) in the rerun viewer")
    p.add_argument("dir", help="run directory (written by solve, or a Fig. 2 point)")
    p.add_argument("--web", action="store_true", help="serve the web viewer (no display needed) and print its URL")
    p.add_argument("--web-port", type=int, default=WEB_VIEWER_PORT, help="HTTP port of the web viewer (with --web)")
    p.add_argument("--grpc-port", type=int, default=GRPC_PORT,
                   help="port of the gRPC server the web viewer reads from (with --web)")
    p.add_argument("--bind", default=VIEWER_BIND, metavar="ADDR",
                   help=f"address the viewer's servers listen on (default {VIEWER_BIND}, this machine only; "
                        "0.0.0.0 for every interface)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; errors a user can cause become one line on stderr and exit status 2."""
    args = build_parser().parse_args(argv)
    command = importlib.import_module(COMMANDS[args.command])
    # one BLAS thread: results do not depend on the core count; sweeps parallelise by process. After the
    # command's import: threadpoolctl limits the libraries loaded so far (numpy's and scipy's OpenBLAS)
    threadpool_limits(1)
    try:
        return int(command.run(args) or 0)
    except IrsLibError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
