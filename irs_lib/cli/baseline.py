"""``python -m irs_lib baseline PARAMS --out DIR``: the reference solution (straight line, p_avg, aligned
phases) and its certified metrics."""

from __future__ import annotations

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io import atomic
from irs_lib.io.solution import save_solution
from irs_lib.model.validity import far_field_validity


def run(args) -> int:
    params = load_params(args.params, args.overrides)
    system = resolve(params)
    sol = baseline_solution(system)
    metrics = {"scheme": "baseline", "status": "ok", **evaluate(sol, system, params.evaluation).metrics(),
               "far_field_validity": far_field_validity(system, sol.uav_m)}
    save_solution(args.out, sol, params, system, metrics)
    print(atomic.to_json_text(metrics), end="")
    return 0
