"""Property-based tests of the model and the evaluator over random geometries and powers."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.evaluate import evaluate, jamming_gain_upper_bound
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from tests.conftest import system_for

coord = st.floats(-300, 300, allow_nan=False)
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@pytest.mark.slow
@given(gx=coord, gy=coord, jx=coord, jy=coord, ix=coord, iy=coord, iz=st.floats(0, 30), radius=st.floats(0, 40),
       pm_dbm=st.floats(-80, 50), p_dbm=st.floats(-20, 31), lx=st.integers(1, 4), lz=st.integers(1, 4))
def test_evaluator_is_finite_ordered_and_bounded(gx, gy, jx, jy, ix, iy, iz, radius, pm_dbm, p_dbm, lx, lz):
    irs = [ix, iy, iz]
    if np.linalg.norm(np.array(irs) - [jx, jy, 0.0]) < 1.0:
        irs[2] += 1.0                                           # keep the centre admissible
    if np.linalg.norm(np.array(irs) - [gx, gy, 0.0]) < 1.0:
        irs[2] += 1.0                                           # the schema needs a wavelength between GN and IRS
    params, s = system_for(
        "smoke.yaml", f"scenario.gn_m=[{gx},{gy},0]", f"scenario.jammer_center_m=[{jx},{jy},0]",
        f"scenario.jammer_radius_m={radius}", f"scenario.irs.position_m={irs}", f"scenario.irs.lx={lx}",
        f"scenario.irs.lz={lz}", f"radio.jammer_power_dbm={pm_dbm}", f"radio.p_avg_dbm={p_dbm}",
        f"radio.p_max_dbm={p_dbm + 1.76}", "evaluation.volume_samples=60", "evaluation.surface_samples=20",
        "evaluation.mc_samples=40", "evaluation.refine_iterations=5", "evaluation.jammer_irs_min_distance_m=0.5")
    sol = baseline_solution(s)
    ev = evaluate(sol, s, params.evaluation)
    rates = [ev.rate_per_slot_worst_lower_bound_bps_hz, ev.rate_per_slot_worst_bps_hz, ev.rate_static_worst_bps_hz,
             ev.rate_mc_p05_bps_hz, ev.rate_mc_mean_bps_hz]
    assert np.all(np.isfinite(rates)) and min(rates) >= 0
    assert all(a <= b + 1e-9 for a, b in zip(rates, rates[1:]))
    assert ev.rate_static_worst_bps_hz <= ev.rate_nominal_bps_hz + 1e-9
    assert np.all(ev.slot_worst_jamming_gain <= ev.slot_jamming_gain_upper_bound * (1 + 1e-9))


@SETTINGS
@given(seed=st.integers(0, 2**31), radius=st.floats(0.5, 40), rmin=st.floats(0, 3))
def test_gains_are_positive_and_below_the_certified_bound(seed, radius, rmin):
    _, s = system_for("smoke.yaml", f"scenario.jammer_radius_m={radius}",
                      f"evaluation.jammer_irs_min_distance_m={rmin}")
    rng = np.random.default_rng(seed)
    uav = np.column_stack([rng.uniform(-100, 500, 8), rng.uniform(-100, 300, 8), np.full(8, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, (8, s.n_elements))
    reg = JammerRegion.from_system(s)
    pts = reg.sample_volume(50, rng)
    g = channel_gain(s, uav, theta, pts)
    g0 = signal_gain(s, uav, theta)
    assert np.all(np.isfinite(g)) and np.all(g >= 0) and np.all(g0 > 0)
    assert np.all(g.max(axis=1) <= jamming_gain_upper_bound(s, uav) * (1 + 1e-12))
    r = slot_rates_bps_hz(np.full((8, 1), s.p_avg_w), g0[:, None], g, s.jammer_power_w, s.noise_w)
    assert np.all(np.isfinite(r)) and np.all(r >= 0)
