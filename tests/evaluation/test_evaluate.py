from dataclasses import replace

import numpy as np
import pytest

from irs_lib.core.errors import CertificationError
from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.certify import CertifySettings, certify_per_slot
from irs_lib.evaluation.channel_models import evaluate_channel_models
from irs_lib.evaluation.evaluate import (
    evaluate,
    jamming_gain_upper_bound,
    sampled_evaluation,
    slot_worst_case,
)
from irs_lib.io.atomic import to_json_text
from irs_lib.model.channel_model import CHANNEL_MODELS, FarField, with_channel_model
from irs_lib.model.exact import element_positions
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.model.solution import Solution
from tests.conftest import IRS_G, IRS_M, system_for

CASES = [(irs, d) for irs in (IRS_G, IRS_M) for d in (0.0, 20.0)]
MODELS = [(m, c) for m in ("far_field", "exact") for c in ("paper", "physical")]


def _setup(irs, d, *more):
    params, s = system_for("smoke.yaml", f"scenario.irs.position_m={irs}", f"scenario.jammer_radius_m={d}", *more)
    return params, s, baseline_solution(s)


@pytest.mark.parametrize("irs,d", CASES)
def test_ordering_of_the_four_rates(irs, d):
    params, s, sol = _setup(irs, d)
    ev = evaluate(sol, s, params.evaluation)
    tol = 1e-12
    assert ev.rate_per_slot_worst_lower_bound_bps_hz <= ev.rate_per_slot_worst_bps_hz + tol
    assert ev.rate_per_slot_worst_bps_hz <= ev.rate_static_worst_bps_hz + tol
    # the found static worst is within the certified tolerance of the true minimum of the average rate,
    # which no Monte Carlo position can undercut
    assert ev.rate_static_worst_lower_bound_bps_hz <= ev.rate_mc_p05_bps_hz + tol
    assert ev.rate_static_worst_bps_hz <= ev.rate_mc_p05_bps_hz + params.evaluation.certify_tolerance_bps_hz + tol
    assert ev.rate_mc_p05_bps_hz <= ev.rate_mc_mean_bps_hz + tol
    assert ev.rate_static_worst_bps_hz <= ev.rate_nominal_bps_hz + tol
    assert np.all(ev.slot_worst_jamming_gain <= ev.slot_jamming_gain_upper_bound * (1 + 1e-12))
    assert np.all(ev.slot_worst_jamming_gain >= ev.slot_nominal_jamming_gain * (1 - 1e-12))
    assert ev.per_slot_bracket_width_bps_hz >= 0


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_known_location_makes_all_rates_coincide(irs):
    params, s, sol = _setup(irs, 0.0)
    ev = evaluate(sol, s, params.evaluation)
    r = [ev.rate_nominal_bps_hz, ev.rate_per_slot_worst_bps_hz, ev.rate_static_worst_bps_hz, ev.rate_mc_mean_bps_hz,
         ev.rate_mc_p05_bps_hz]
    assert np.allclose(r, r[0], rtol=1e-12)


def test_static_worst_is_no_higher_than_any_sampled_position():
    params, s, sol = _setup(IRS_M, 20.0)
    ev = evaluate(sol, s, params.evaluation)
    reg = JammerRegion.from_system(s)
    pts = reg.sample_volume(500, np.random.default_rng(99))            # samples the evaluator never saw
    g0 = signal_gain(s, sol.uav_m, sol.theta)
    gm = channel_gain(s, sol.uav_m, sol.theta, pts)
    avg = slot_rates_bps_hz(sol.p_w[:, None], g0[:, None], gm, s.jammer_power_w, s.noise_w).mean(axis=0)
    tol = params.evaluation.certify_tolerance_bps_hz
    # no unseen position is below the certified lower bounds; the found values are within the tolerance
    assert ev.rate_static_worst_lower_bound_bps_hz <= avg.min() + 1e-12
    assert ev.rate_static_worst_bps_hz <= avg.min() + tol + 1e-12
    slot_min = slot_rates_bps_hz(sol.p_w[:, None], g0[:, None], gm, s.jammer_power_w, s.noise_w).min(axis=1)
    slot_lb = slot_rates_bps_hz(sol.p_w, g0, ev.slot_jamming_gain_upper_bound, s.jammer_power_w, s.noise_w)
    assert np.all(slot_lb <= slot_min + 1e-12)
    assert np.all(ev.slot_worst_rate_bps_hz <= slot_min + tol + 1e-12)


def test_refinement_finds_worse_positions_than_the_samples_alone():
    """The design-side sampled search: its compass refinement only improves on its samples."""
    params, s, sol = _setup(IRS_M, 20.0)
    ref = sampled_evaluation(sol, s, params.evaluation, 5)
    raw = sampled_evaluation(sol, s, params.evaluation.model_copy(update={"refine_iterations": 0}), 5)
    assert ref.rate_per_slot_worst_bps_hz <= raw.rate_per_slot_worst_bps_hz + 1e-12
    assert ref.rate_static_worst_bps_hz <= raw.rate_static_worst_bps_hz + 1e-12


def test_bound_is_exact_without_irs_and_a_known_jammer():
    params, s = system_for("smoke.yaml", "design.scheme=no_irs", "scenario.irs=null", "scenario.jammer_radius_m=0")
    sol = baseline_solution(s)
    ev = evaluate(sol, s, params.evaluation)
    assert np.allclose(ev.slot_jamming_gain_upper_bound, ev.slot_nominal_jamming_gain, rtol=1e-12)
    assert ev.per_slot_bracket_width_bps_hz == pytest.approx(0.0, abs=1e-12)


def test_upper_bound_holds_on_random_phases_and_positions(rng):
    params, s = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}")
    reg = JammerRegion.from_system(s)
    uav = np.column_stack([rng.uniform(0, 400, 30), rng.uniform(0, 200, 30), np.full(30, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, size=(30, s.n_elements))
    pts = np.concatenate([reg.sample_volume(2000, rng), reg.sample_exclusion_sphere(300, rng)])
    gm = channel_gain(s, uav, theta, pts)
    assert np.all(gm.max(axis=1) <= jamming_gain_upper_bound(s, uav))


def test_evaluation_is_deterministic():
    params, s, sol = _setup(IRS_G, 20.0)
    first, second = (to_json_text(evaluate(sol, s, params.evaluation).metrics()) for _ in range(2))
    assert first == second


@pytest.mark.parametrize("irs,d", CASES)
def test_certified_brackets_are_within_the_tolerance(irs, d):
    """Every slot's bracket and the static one are at most the tolerance; with D_m = 0 exactly zero."""
    params, s, sol = _setup(irs, d)
    ev = evaluate(sol, s, params.evaluation)
    tol = params.evaluation.certify_tolerance_bps_hz
    slot_lb = slot_rates_bps_hz(sol.p_w, ev.slot_signal_gain, ev.slot_jamming_gain_upper_bound, s.jammer_power_w,
                                s.noise_w)
    assert ev.certify_converged
    assert np.all(ev.slot_worst_rate_bps_hz - slot_lb <= tol + 1e-12)
    assert np.all(slot_lb <= ev.slot_worst_rate_bps_hz + 1e-12)
    assert 0.0 <= ev.static_bracket_width_bps_hz <= tol + 1e-12
    if d == 0.0:
        assert ev.per_slot_bracket_width_bps_hz == 0.0 and ev.static_bracket_width_bps_hz == 0.0
    # the reported positions are admissible
    reg = JammerRegion.from_system(s)
    assert np.all(reg.admissible(ev.slot_worst_jammer_m)) and reg.admissible(ev.static_worst_jammer_m)


@pytest.mark.slow
@pytest.mark.parametrize("model, convention", MODELS)
def test_independent_searches_never_beat_the_certified_bound(model, convention):
    """Denser sampled searches with other seeds (the kind that found worse positions than the old
    evaluator's, under the physical convention and the exact channel too) land inside the certified
    bracket: never below the certified lower bound."""
    params, s, sol = _setup(IRS_M, 20.0, f"scenario.channel_model={model}", f"scenario.cascade_convention={convention}")
    ev = evaluate(sol, s, params.evaluation)
    assert ev.method == "certified" and ev.certify_converged
    dense = params.evaluation.model_copy(update={"volume_samples": 3000, "surface_samples": 1000,
                                                 "refine_iterations": 30,
                                                 "refine_candidates": 4})
    slot_lb = slot_rates_bps_hz(sol.p_w, ev.slot_signal_gain, ev.slot_jamming_gain_upper_bound, s.jammer_power_w,
                                s.noise_w)
    for seed in (1, 2, 3):
        other = sampled_evaluation(sol, s, dense, seed)
        assert np.all(other.slot_worst_rate_bps_hz >= slot_lb - 1e-12)
        assert other.rate_static_worst_bps_hz >= ev.rate_static_worst_lower_bound_bps_hz - 1e-12


def test_more_power_helps_and_more_jamming_hurts():
    params, s, sol = _setup(IRS_G, 20.0)
    base = evaluate(sol, s, params.evaluation)
    louder = evaluate(sol, s.with_jammer(jammer_power_w=2 * s.jammer_power_w), params.evaluation)
    stronger = evaluate(Solution(sol.q_m, sol.p_w * 1.2, sol.theta), s, params.evaluation)
    for name in ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz",
                 "rate_mc_mean_bps_hz"):
        assert getattr(louder, name) < getattr(base, name) < getattr(stronger, name)


def test_exact_upper_bound_holds(rng):
    """The evaluator's certified bound under the exact model is above every sampled jamming gain."""
    _, s = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.irs.lx=3", "scenario.irs.lz=3")
    s = replace(s, channel_model="exact")
    reg = JammerRegion.from_system(s)
    uav = np.column_stack([rng.uniform(0, 400, 20), rng.uniform(0, 200, 20), np.full(20, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, size=(20, s.n_elements))
    pts = np.concatenate([reg.sample_volume(2000, rng), reg.sample_exclusion_sphere(300, rng)])
    gm = channel_gain(s, uav, theta, pts)
    ub = jamming_gain_upper_bound(s, uav)
    assert np.all(gm.max(axis=1) <= ub)
    # with the jammer known the bound is the constructive sum at its position
    s0 = replace(s, jammer_radius_m=0.0)
    d_mu = np.linalg.norm(uav - s0.jammer_center_m, axis=1)
    d_mr = np.linalg.norm(element_positions(s0) - s0.jammer_center_m, axis=1)
    d_ru = np.linalg.norm(uav[:, None, :] - element_positions(s0), axis=-1)
    exact = (np.sqrt(s0.rho) / d_mu + s0.rho * np.sum(1 / (d_mr * d_ru), axis=1)) ** 2
    assert np.allclose(jamming_gain_upper_bound(s0, uav), exact, rtol=1e-12)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_exact_evaluation_keeps_the_ordering_and_differs(irs):
    params, s, sol = _setup(irs, 20.0)
    sph = evaluate(sol, with_channel_model(s, "exact"), params.evaluation)
    ff = evaluate(sol, s, params.evaluation)
    tol = 1e-12
    assert sph.method == "certified" and sph.certify_converged
    assert sph.per_slot_bracket_width_bps_hz <= params.evaluation.certify_tolerance_bps_hz
    assert sph.rate_per_slot_worst_lower_bound_bps_hz <= sph.rate_per_slot_worst_bps_hz + tol
    assert sph.rate_per_slot_worst_bps_hz <= sph.rate_static_worst_bps_hz + tol <= sph.rate_nominal_bps_hz + 2 * tol
    assert np.all(sph.slot_worst_jamming_gain <= sph.slot_jamming_gain_upper_bound * (1 + 1e-12))
    assert sph.rate_nominal_bps_hz != ff.rate_nominal_bps_hz


@pytest.mark.parametrize("irs,d", [(IRS_G, 20.0), (IRS_M, 20.0), (IRS_G, 0.0)])
def test_chunked_evaluation_equals_the_unchunked_one(irs, d):
    """N = 150 slots in chunks of 64 (64 + 64 + 22) against one chunk of all of them: every field identical."""
    params, s, sol = _setup(irs, d, "mobility.flight_time_s=75")
    rng = np.random.default_rng(3)
    sol = Solution(sol.q_m, sol.p_w * rng.uniform(0.5, 1.5, s.n_slots), rng.uniform(0, 2 * np.pi, sol.theta.shape))
    whole = sampled_evaluation(sol, s, params.evaluation, 7, chunk_slots=1024)
    parts = sampled_evaluation(sol, s, params.evaluation, 7, chunk_slots=64)
    for name in whole.__dataclass_fields__:
        a, b = getattr(whole, name), getattr(parts, name)
        if a is None or b is None:                              # the several-jammer fields, None for one
            assert a is None and b is None, name
            continue
        same = a == b if isinstance(a, (str, bool, int)) else np.array_equal(a, b, equal_nan=True)
        assert same, name


@pytest.mark.parametrize("model, convention", MODELS)
def test_worst_certifies_the_designs_own_model_and_convention(model, convention):
    """``python -m irs_lib worst`` (slot_worst_case) certifies under the system's channel model and cascade
    convention: it names them, and its bracket is the per-slot certificate of that slot under them, which the
    other convention's certificate is not (the paper's convention certified for every design was the bug)."""
    params, s, sol = _setup(IRS_M, 20.0, "scenario.irs.lx=4", "scenario.irs.lz=4",
                            f"scenario.channel_model={model}", f"scenario.cascade_convention={convention}")
    slot = 7
    out = slot_worst_case(sol, s, params.evaluation, slot)
    assert (out["channel_model"], out["cascade_convention"]) == (model, convention)
    assert out["converged"] and out["bracket_bps_hz"] <= params.evaluation.certify_tolerance_bps_hz
    sl = slice(slot, slot + 1)
    uav, theta, p = sol.uav_m[sl], sol.theta[sl], sol.p_w[sl]
    own = certify_per_slot(s, uav, theta, p, signal_gain(s, uav, theta), CertifySettings())
    assert out["rate_lower_bound_bps_hz"] == float(own.rate_lower_bound_bps_hz[0])
    # the rate at the reported position, under the design's own channel
    g0 = signal_gain(s, uav, theta)
    gm = channel_gain(s, uav, theta, np.array([out["worst_jammer_m"]]))
    at = slot_rates_bps_hz(p[:, None], g0[:, None], gm, s.jammer_power_w, s.noise_w)[0, 0]
    assert at == pytest.approx(out["rate_worst_bps_hz"], rel=1e-9)
    other = replace(s, cascade_convention="physical" if convention == "paper" else "paper")
    theirs = certify_per_slot(other, uav, theta, p, g0, CertifySettings())
    assert abs(float(theirs.rate_lower_bound_bps_hz[0]) - out["rate_lower_bound_bps_hz"]) > 2 * out["tolerance_bps_hz"]


class _Pattern(FarField):
    """A third channel model registered without a certified bound (the far field's channel, another name)."""

    name = "pattern"


def test_a_model_without_a_bound_is_refused_by_every_entry_point(monkeypatch):
    """evaluate, slot_worst_case (the CLI's worst) and the channel-model comparison refuse in one line, before
    any work, a channel model the branch and bound has no bound for; none falls back to the sampled search."""
    monkeypatch.setitem(CHANNEL_MODELS, _Pattern.name, _Pattern())
    params, s, sol = _setup(IRS_M, 20.0)
    third = replace(s, channel_model="pattern")
    assert signal_gain(third, sol.uav_m, sol.theta).shape == (s.n_slots,)       # the model itself works
    for call in (lambda: evaluate(sol, third, params.evaluation),
                 lambda: slot_worst_case(sol, third, params.evaluation, 0),
                 lambda: evaluate_channel_models(sol, s, params.evaluation, models=("far_field", "pattern"))):
        with pytest.raises(CertificationError, match="'pattern'") as err:
            call()
        assert "\n" not in str(err.value) and "certified" in str(err.value)


def test_the_static_search_reports_its_own_boxes_against_its_budget():
    """certify_static_boxes is the static search's box count: part of certify_boxes, and at most its budget,
    which a budget smaller than the search needs reaches (the run then reports converged false)."""
    params, s, sol = _setup(IRS_M, 20.0)
    ev = evaluate(sol, s, params.evaluation)
    m = ev.metrics()
    assert 0 < m["certify_static_boxes"] < m["certify_boxes"]
    budget = m["certify_static_boxes"] // 4
    capped = evaluate(sol, s, params.evaluation.model_copy(update={"certify_max_boxes_static": budget}))
    assert capped.certify_static_boxes <= budget and not capped.certify_converged
    assert capped.rate_static_worst_lower_bound_bps_hz <= ev.rate_static_worst_lower_bound_bps_hz + 1e-12
