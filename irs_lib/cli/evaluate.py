"""``python -m irs_lib evaluate DIR [--tolerance T]``: a solution directory's metrics recomputed (worst cases
certified to T bit/s/Hz), printed as JSON."""

from __future__ import annotations

from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io import atomic
from irs_lib.io.solution import load_solution


def run(args) -> int:
    sol, params, system = load_solution(args.dir)
    ev = evaluate(sol, system, params.evaluation, tolerance_bps_hz=args.tolerance)
    print(atomic.to_json_text(ev.metrics()), end="")
    return 0
