"""``python -m irs_lib check DIR``: every constraint of a solution; exit status 1 naming each violation."""

from __future__ import annotations

from irs_lib.evaluation.check import constraint_violations
from irs_lib.io.solution import load_solution


def run(args) -> int:
    sol, _, system = load_solution(args.dir)
    violations = constraint_violations(sol, system)
    for v in violations:
        print(f"violation: {v}")
    if not violations:
        print(f"{args.dir}: all constraints hold")
    return 1 if violations else 0
