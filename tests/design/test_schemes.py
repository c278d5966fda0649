import numpy as np
import pytest

from irs_lib.design.initial_trajectory import straight_line
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.check import constraint_violations
from irs_lib.evaluation.evaluate import evaluate
from tests.conftest import system_for


@pytest.mark.parametrize("scheme, extra", [
    ("proposed", []), ("no_irs", ["scenario.irs=null"]), ("non_robust", []), ("straight_line", []),
    ("random_phases", []),
])
def test_every_scheme_runs_and_is_feasible(scheme, extra):
    params, s = system_for("smoke.yaml", f"design.scheme={scheme}", *extra)
    run = run_scheme(params)
    sol = run.result.solution
    assert constraint_violations(sol, s) == []
    m = run.metrics()
    assert m["scheme"] == scheme and m["status"] == "ok"
    assert sol.theta.shape == (s.n_slots, s.n_elements)
    if scheme == "straight_line":
        assert np.allclose(sol.q_m, straight_line(s))
    if scheme == "non_robust":
        assert run.design_system.jammer_radius_m == 0.0 and m["design_jammer_radius_m"] == 0.0
        # the reported rates are the evaluator's on the TRUE uncertainty
        assert m["rate_per_slot_worst_bps_hz"] == evaluate(sol, s, params.evaluation).rate_per_slot_worst_bps_hz
    if scheme == "random_phases":
        fixed = np.random.default_rng([params.design.seed, 3]).uniform(0.0, 2.0 * np.pi, size=sol.theta.shape)
        assert np.array_equal(sol.theta, fixed)                 # the phases are never optimised
        assert np.isnan(run.result.history[0]["p2_objective_bps_hz"])


def test_robust_design_beats_the_non_robust_one_on_the_worst_case():
    """The reported per-slot worst rates are certified to lie within a bracket above the true ones
    (evaluation.certify_tolerance_bps_hz), so the comparison allows that bracket."""
    params, _ = system_for("smoke.yaml")
    robust = run_scheme(params).metrics()
    non_robust = params.model_copy(update={"design": params.design.model_copy(update={"scheme": "non_robust"})})
    naive = run_scheme(non_robust).metrics()
    bracket = params.evaluation.certify_tolerance_bps_hz
    assert robust["rate_per_slot_worst_bps_hz"] >= naive["rate_per_slot_worst_bps_hz"] - bracket


def test_same_parameters_same_numbers():
    params, _ = system_for("smoke.yaml")
    a, b = run_scheme(params), run_scheme(params)
    assert a.metrics() == b.metrics()
    for k in ("q_m", "p_w", "theta"):
        assert np.array_equal(getattr(a.result.solution, k), getattr(b.result.solution, k))
