import numpy as np
import pytest

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.evaluate import evaluate, jamming_gain_upper_bound
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.model.solution import Solution
from tests.conftest import IRS_G, IRS_M, system_for

CASES = [(irs, d) for irs in (IRS_G, IRS_M) for d in (0.0, 20.0)]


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
    assert ev.rate_static_worst_bps_hz <= ev.rate_mc_p05_bps_hz + tol
    assert ev.rate_mc_p05_bps_hz <= ev.rate_mc_mean_bps_hz + tol
    assert ev.rate_static_worst_bps_hz <= ev.rate_nominal_bps_hz + tol
    assert np.all(ev.slot_worst_jamming_gain <= ev.slot_jamming_gain_upper_bound * (1 + 1e-12))
    assert np.all(ev.slot_worst_jamming_gain >= ev.slot_nominal_jamming_gain * (1 - 1e-12))
    assert ev.per_slot_bracket_width_bps_hz >= 0


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_known_location_makes_all_rates_coincide(irs):
    params, s, sol = _setup(irs, 0.0)
    ev = evaluate(sol, s, params.evaluation)
    r = [ev.rate_nominal_bps_hz, ev.rate_per_slot_worst_bps_hz, ev.rate_static_worst_bps_hz, ev.rate_mc_mean_bps_hz, ev.rate_mc_p05_bps_hz]
    assert np.allclose(r, r[0], rtol=1e-12)


def test_static_worst_is_no_higher_than_any_sampled_position():
    params, s, sol = _setup(IRS_M, 20.0)
    ev = evaluate(sol, s, params.evaluation)
    reg = JammerRegion.from_system(s)
    pts = reg.sample_volume(500, np.random.default_rng(99))            # samples the evaluator never saw
    g0 = signal_gain(s, sol.uav_m, sol.theta)
    gm = channel_gain(s, sol.uav_m, sol.theta, pts)
    avg = slot_rates_bps_hz(sol.p_w[:, None], g0[:, None], gm, s.jammer_power_w, s.noise_w).mean(axis=0)
    # unseen positions are (almost surely) no worse than the refined static worst
    assert ev.rate_static_worst_bps_hz <= avg.min() + 1e-9
    # and the per-slot worst is no higher than any unseen position's per-slot rates
    slot_min = slot_rates_bps_hz(sol.p_w[:, None], g0[:, None], gm, s.jammer_power_w, s.noise_w).min(axis=1)
    assert ev.rate_per_slot_worst_bps_hz <= slot_min.mean() + 1e-9


def test_refinement_finds_worse_positions_than_the_samples_alone():
    params, s, sol = _setup(IRS_M, 20.0)
    ref = evaluate(sol, s, params.evaluation)
    raw = evaluate(sol, s, params.evaluation.model_copy(update={"refine_iterations": 0}))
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
    assert evaluate(sol, s, params.evaluation).metrics() == evaluate(sol, s, params.evaluation).metrics()


def test_more_power_helps_and_more_jamming_hurts():
    params, s, sol = _setup(IRS_G, 20.0)
    base = evaluate(sol, s, params.evaluation)
    louder = evaluate(sol, s.with_jammer(jammer_power_w=2 * s.jammer_power_w), params.evaluation)
    stronger = evaluate(Solution(sol.q_m, sol.p_w * 1.2, sol.theta), s, params.evaluation)
    for name in ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz", "rate_mc_mean_bps_hz"):
        assert getattr(louder, name) < getattr(base, name) < getattr(stronger, name)


@pytest.mark.parametrize("irs,d", [(IRS_G, 20.0), (IRS_M, 20.0), (IRS_G, 0.0)])
def test_chunked_evaluation_equals_the_unchunked_one(irs, d):
    """N = 150 slots in chunks of 64 (64 + 64 + 22) against one chunk of all of them: every field identical."""
    params, s, sol = _setup(irs, d, "mobility.flight_time_s=75")
    rng = np.random.default_rng(3)
    sol = Solution(sol.q_m, sol.p_w * rng.uniform(0.5, 1.5, s.n_slots), rng.uniform(0, 2 * np.pi, sol.theta.shape))
    whole = evaluate(sol, s, params.evaluation, chunk_slots=1024)
    parts = evaluate(sol, s, params.evaluation, chunk_slots=64)
    for name in whole.__dataclass_fields__:
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name
