"""Algorithm 2: monotone evaluated objective, termination, feasibility, fault handling, physics; the P2
settings built from the parameter file."""

import numpy as np
import pytest

from irs_lib.core.errors import SolverError
from irs_lib.design.ao import ConsistentStep, Designer, run_design
from irs_lib.design.schemes import run_scheme
from irs_lib.design.settings import p2_settings
from irs_lib.evaluation.check import constraint_violations
from irs_lib.evaluation.evaluate import evaluate, sampled_evaluation
from irs_lib.io.atomic import to_json_text
from irs_lib.model.gains import channel_gain, link_vectors
from irs_lib.solvers.phases.settings import P2Settings
from tests.conftest import IRS_M, system_for


def test_objective_never_decreases_and_the_result_is_feasible():
    params, s = system_for("smoke.yaml")
    res = run_design(params, s)
    best = [r["best_objective_bps_hz"] for r in res.history]
    assert all(b2 >= b1 for b1, b2 in zip(best, best[1:]))
    assert res.history[-1]["best_objective_bps_hz"] == pytest.approx(res.evaluation.rate_per_slot_worst_bps_hz)
    assert len(res.history) <= params.design.max_ao_iterations + 1
    assert constraint_violations(res.solution, s) == []
    assert res.status == "ok" and res.events == []
    # every accepted row improved on the previous best, every rejected row did not
    for prev, row in zip(res.history, res.history[1:]):
        if row["accepted"]:
            assert row["objective_bps_hz"] > prev["best_objective_bps_hz"]
        else:
            assert row["best_objective_bps_hz"] == prev["best_objective_bps_hz"]


def test_the_design_side_objective_is_the_sampled_evaluators_on_the_final_triple():
    """Algorithm 2's objective is the design-side (sampled, own seed) evaluation of the accepted triple;
    the certified evaluator brackets the true worst case below that in-sample figure."""
    params, s = system_for("smoke.yaml")
    res = run_design(params, s)
    again = sampled_evaluation(res.solution, s, params.evaluation, params.design.acceptance_seed)
    assert (again.rate_per_slot_worst_bps_hz == res.evaluation.rate_per_slot_worst_bps_hz
            == res.history[-1]["best_objective_bps_hz"])
    certified = evaluate(res.solution, s, params.evaluation)
    assert certified.method == "certified" and res.evaluation.method == "sampled"
    # the sampled search's worst is a real position's rate, so it is never below the certified lower bound
    # (up to rounding); the certified worst is within its bracket of that lower bound in every slot
    bracket = params.evaluation.certify_tolerance_bps_hz
    assert certified.rate_per_slot_worst_lower_bound_bps_hz <= res.evaluation.rate_per_slot_worst_bps_hz + 1e-12
    assert np.all(certified.slot_worst_rate_bps_hz - bracket - 1e-12 <= res.evaluation.slot_worst_rate_bps_hz)


def test_the_acceptance_seed_changes_the_design_not_the_reported_evaluation(tmp_path):
    """Held out: another design-side seed gives another design; the certified evaluation of a fixed
    solution does not depend on it, and evaluating the same solution twice gives identical bytes."""
    params_a, s = system_for("smoke.yaml")
    params_b, _ = system_for("smoke.yaml", "design.acceptance_seed=12345")
    res_a, res_b = run_design(params_a, s), run_design(params_b, s)
    assert [h["objective_bps_hz"] for h in res_a.history] != [h["objective_bps_hz"] for h in res_b.history]
    ev_a = to_json_text(evaluate(res_a.solution, s, params_a.evaluation).metrics())
    ev_b = to_json_text(evaluate(res_a.solution, s, params_b.evaluation).metrics())
    assert ev_a == ev_b == to_json_text(evaluate(res_a.solution, s, params_a.evaluation).metrics())


@pytest.mark.parametrize("step", ["P1", "P2", "P3", "evaluate"])
def test_a_failing_subproblem_keeps_the_last_iterate_and_is_recorded(step):
    params, s = system_for("smoke.yaml")
    calls = {"n": 0}

    def faults(name):
        if name == step:
            calls["n"] += 1
            # let the start succeed, then fail once at the first iteration
            if calls["n"] == (3 if step in ("P1", "P2") else 2):
                raise SolverError(step, "infeasible", "injected")

    des = Designer(params, s, faults=faults)
    res = run_design(params, s, designer=des)
    assert res.status == "degraded"
    assert any(step in e or "infeasible" in e for e in res.events)
    assert constraint_violations(res.solution, s) == []
    best = [r["best_objective_bps_hz"] for r in res.history]
    assert all(b2 >= b1 for b1, b2 in zip(best, best[1:]))


def test_non_finite_output_is_treated_as_a_failure(monkeypatch):
    params, s = system_for("smoke.yaml")
    des = Designer(params, s)
    real = des.power
    state = {"n": 0}

    def nan_power(uav, theta):
        state["n"] += 1
        p = real(uav, theta)
        return p * np.nan if state["n"] == 3 else p

    monkeypatch.setattr(des, "power", nan_power)
    res = run_design(params, s, designer=des)
    assert res.status == "degraded" and np.all(np.isfinite(res.solution.p_w))


def test_weak_jammer_sends_the_uav_towards_the_gn():
    params, s = system_for("smoke.yaml", "radio.jammer_power_dbm=-100", "design.initial_trajectory=straight_line",
                           "scenario.jammer_radius_m=0")
    res = run_design(params, s)
    d0 = np.linalg.norm(res.trajectories[0][1:, :2] - s.gn_m[:2], axis=1).mean()
    d1 = np.linalg.norm(res.solution.q_m[1:, :2] - s.gn_m[:2], axis=1).mean()
    assert d1 < d0 - 5.0


def test_irs_near_a_known_jammer_suppresses_the_jamming():
    params, s = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=0",
                           "scenario.irs.lx=10", "scenario.irs.lz=10")
    run = run_scheme(params)
    sol = run.result.solution
    w = link_vectors(s, sol.uav_m, s.jammer_center_m)                      # (N, L+1) jammer link vectors
    designed = channel_gain(s, sol.uav_m, sol.theta, s.jammer_center_m[None, :])[:, 0]
    direct_only = np.abs(w[:, -1]) ** 2
    gain_db = 10 * np.log10(designed / direct_only)
    # the deepest possible cancellation: every reflected path against the direct one
    ratio = np.abs(w[:, :-1]).sum(axis=1) / np.abs(w[:, -1])
    deepest_db = 20 * np.log10(np.abs(1 - ratio))
    assert np.all(ratio < 1)
    assert np.median(gain_db) < 0.5 * np.median(deepest_db) < -3.0


def test_a_design_does_not_depend_on_what_ran_before_it_in_the_process():
    """The cached convex problems are re-solved from scratch (no solver warm start), so a design gives the
    same bytes whether it runs first in a process or after others (as sweep workers run them)."""
    pa, sa = system_for("smoke.yaml", "radio.jammer_power_dbm=-20", "scenario.jammer_radius_m=0",
                        "design.scheme=no_irs", "scenario.irs=null")
    pb, sb = system_for("smoke.yaml", "radio.jammer_power_dbm=-60", "scenario.jammer_radius_m=0",
                        "design.scheme=no_irs", "scenario.irs=null")
    first = run_design(pa, sa).solution
    run_design(pb, sb)                      # shares the cached P3 problem of the same size and case
    again = run_design(pa, sa).solution
    for name in ("q_m", "p_w", "theta"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name


def test_the_p2_settings_come_from_the_design_section():
    """One function builds P2's settings from params.design; the Designer uses them, with its method override."""
    params, s = system_for("smoke.yaml", "design.mu1=0.002", "design.max_alpha_iterations=7",
                           "design.n_randomisations=3", "design.p2_method=maxmin")
    expected = P2Settings(method="maxmin", mu1=0.002, max_alpha_iterations=7, n_randomisations=3)
    assert p2_settings(params.design) == expected
    assert Designer(params, s).p2_settings == expected
    assert Designer(params, s, p2_method="sdr_fast").p2_settings == P2Settings(
        method="sdr_fast", mu1=0.002, max_alpha_iterations=7, n_randomisations=3)


def test_the_consistent_step_is_one_named_result():
    params, s = system_for("smoke.yaml")
    designer = Designer(params, s)
    q = run_design(params, s, designer=designer).trajectories[0]
    step = designer.consistent(q, np.full(s.n_slots, s.p_avg_w))
    assert isinstance(step, ConsistentStep)
    assert np.array_equal(step.solution.q_m, q) and step.solution.theta.shape == (s.n_slots, s.n_elements)
    assert step.phase_design is not None and np.array_equal(step.phase_design.theta, step.solution.theta)
    assert step.time_p1_s > 0 and step.time_p2_s > 0
