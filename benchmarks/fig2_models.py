"""``python -m benchmarks.fig2_models``: the six Fig. 2 cases under both IRS channel models, certified.

For each case (IRS-G, IRS-M and w/o IRS at D_m = 0 and 20 m, the paper profile's Fig. 2 file): the far-field
design on the far-field channel, the same design on the exact (spherical-wave) channel, and the exact design
(``scenario.channel_model: exact``, warm-started from the far-field design, ``design.warm_start: far_field``) on
the exact channel. Each is certified per slot and static by :func:`irs_lib.evaluation.evaluate.evaluate` under
its channel's own admissible region (the exact model's keeps the jammer r_min from every element), and printed
as ``value [certified lower bound]``. The exact design is the ``exact_fig2`` sweep's point; the middle column is
what the paper's design would get on the physical channel. Not part of ``make test`` (about 7 min on one core).
"""

from __future__ import annotations

import argparse
import sys
import time

from threadpoolctl import threadpool_limits

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.evaluate import Evaluation, evaluate

CASES = [("IRS-G", [201.0, 100.0, 5.0]), ("IRS-M", [251.0, 50.0, 5.0]), ("w/o IRS", None)]
RADII_M = (0.0, 20.0)


def _bracket(value: float, lower: float) -> str:
    return f"{value:.4f}" if value - lower < 5e-5 else f"{value:.4f} [{lower:.4f}]"


def _cell(ev: Evaluation) -> str:
    """Per-slot worst / static worst, each with its certified lower bound where the bracket is not closed."""
    return (f"{_bracket(ev.rate_per_slot_worst_bps_hz, ev.rate_per_slot_worst_lower_bound_bps_hz)} / "
            f"{_bracket(ev.rate_static_worst_bps_hz, ev.rate_static_worst_lower_bound_bps_hz)}")


def case_row(params_file: str, irs_m: list[float] | None, radius_m: float) -> tuple[str, str, str]:
    """The three cells of one case (far-field design on far field, on exact; exact design on exact). With an
    IRS the far-field design is the warm start's own (designed once); w/o IRS there is no IRS channel, so
    the one design is evaluated on each system."""
    overrides = [f"scenario.jammer_radius_m={radius_m}"]
    if irs_m is None:
        overrides += ["design.scheme=no_irs", "scenario.irs=null"]
    else:
        overrides += [f"scenario.irs.position_m={irs_m}"]
    far_params = load_params(params_file, overrides)
    exact_params = load_params(params_file, overrides + ["scenario.channel_model=exact"]
                               + ([] if irs_m is None else ["design.warm_start=far_field"]))
    exact = run_scheme(exact_params)
    if exact.warm_start is None:
        far_solution, far_on_exact = exact.result.solution, exact.evaluation
    else:
        far_solution, far_on_exact = exact.warm_start.far_field.solution, exact.warm_start.far_field_evaluation
    far_on_far = evaluate(far_solution, resolve(far_params), far_params.evaluation)
    return _cell(far_on_far), _cell(far_on_exact), _cell(exact.evaluation)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.fig2_models", description=__doc__.split("\n")[0])
    parser.add_argument("--params", default="params/fig2.yaml", help="the Fig. 2 file (default params/fig2.yaml)")
    args = parser.parse_args(argv)
    threadpool_limits(1)
    print("| case | far-field design, far-field channel | same design, exact channel | exact design, exact channel |")
    print("|---|---|---|---|")
    for name, irs_m in CASES:
        for radius_m in RADII_M:
            t0 = time.perf_counter()
            cells = case_row(args.params, irs_m, radius_m)
            wall_s = time.perf_counter() - t0
            print(f"| {name}, D_m = {radius_m:g} | " + " | ".join(cells) + f" |  <!-- {wall_s:.0f} s -->", flush=True)
    print("Each cell: per-slot worst rate / static worst rate, bit/s/Hz, [certified lower bound] where the bracket "
          "is open.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
