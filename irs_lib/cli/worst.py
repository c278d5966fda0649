"""``python -m irs_lib worst DIR --slot n``: the certified worst jammer position of one slot, with its bracket
(JSON)."""

from __future__ import annotations

from irs_lib.evaluation.evaluate import slot_worst_case
from irs_lib.io import atomic
from irs_lib.io.solution import load_solution


def run(args) -> int:
    sol, params, system = load_solution(args.dir)
    print(atomic.to_json_text(slot_worst_case(sol, system, params.evaluation, args.slot, args.tolerance)), end="")
    return 0
