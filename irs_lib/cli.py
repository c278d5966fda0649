"""Command line: ``python -m irs_lib <command> ...``.

Commands
- ``baseline PARAMS --out DIR [--set k=v ...]``: write the reference solution and its metrics.
- ``evaluate DIR``: recompute the metrics of a solution directory and print them as JSON.
- ``check DIR``: check every constraint; exit status 1 naming each violation.
Errors in parameters or files print one line per problem (no traceback) and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .atomic import to_json_text
from .errors import IrsLibError


def _add_params_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("params", help="parameter file (YAML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a parameter (validated like the file); repeatable")


def cmd_baseline(args) -> int:
    from .baseline import baseline_solution
    from .evaluate import evaluate
    from .params import load_params, resolve
    from .solution import save_solution

    params = load_params(args.params, args.overrides)
    system = resolve(params)
    sol = baseline_solution(system)
    metrics = {"scheme": "baseline", "status": "ok", **evaluate(sol, system, params.evaluation).metrics()}
    save_solution(args.out, sol, params, system, metrics)
    print(to_json_text(metrics), end="")
    return 0


def cmd_evaluate(args) -> int:
    from .evaluate import evaluate
    from .solution import load_solution

    sol, params, system = load_solution(args.dir)
    print(to_json_text(evaluate(sol, system, params.evaluation).metrics()), end="")
    return 0


def cmd_check(args) -> int:
    from .check import constraint_violations
    from .solution import load_solution

    sol, _, system = load_solution(args.dir)
    violations = constraint_violations(sol, system)
    for v in violations:
        print(f"violation: {v}")
    if not violations:
        print(f"{args.dir}: all constraints hold")
    return 1 if violations else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m irs_lib", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("baseline", help="write the reference solution (straight line, p_avg, aligned phases)")
    _add_params_args(p)
    p.add_argument("--out", required=True, help="solution directory to write")
    p.set_defaults(func=cmd_baseline)
    p = sub.add_parser("evaluate", help="recompute and print a solution's metrics (JSON)")
    p.add_argument("dir")
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("check", help="check every constraint of a solution")
    p.add_argument("dir")
    p.set_defaults(func=cmd_check)
    from . import cli_solve  # registers solve / reproduce when present

    cli_solve.register(sub)
    return parser


def _single_threaded_blas() -> None:
    """One BLAS thread: results do not depend on the machine's core count, and sweeps parallelise by process."""
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass


def main(argv: list[str] | None = None) -> int:
    _single_threaded_blas()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except IrsLibError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
