"""Both certificates of one design (irs_lib.evaluation.certify.worst_case): the ordering holds, every reported
position lies in the region, and the edge cases (D_m = 0, no IRS) are exact."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.certify import CertifySettings, certify_per_slot, certify_worst_case
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import ADMISSIBLE_TOL_M, JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import deployment, random_design, region_excess_m, smoke_system


def test_ordering_lower_bound_per_slot_static(small_case):
    system, design, _, _ = small_case
    cert = certify_worst_case(system, *design)
    ps, st = cert.per_slot, cert.static
    assert np.all(ps.rate_lower_bound_bps_hz <= ps.worst_rate_bps_hz)
    assert ps.mean_rate_lower_bound_bps_hz <= ps.mean_worst_rate_bps_hz <= st.worst_rate_bps_hz
    assert st.rate_lower_bound_bps_hz <= st.worst_rate_bps_hz
    assert ps.converged and st.converged


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_zero_radius_is_exact(irs, rng):
    system = deployment(irs, 3, 3, "scenario.jammer_radius_m=0")
    uav, theta, p, g0 = random_design(system, rng, 5)
    cert = certify_worst_case(system, uav, theta, p, g0)
    g = channel_gain(system, uav, theta, system.jammer_center_m[None])[:, 0]
    np.testing.assert_allclose(cert.per_slot.worst_gain, g, rtol=1e-12)
    assert np.all(cert.per_slot.bracket_bps_hz == 0.0) and cert.static.bracket_bps_hz == 0.0
    assert np.all(cert.per_slot.worst_jammer_m == system.jammer_center_m)


def test_no_irs_is_the_closest_point(rng):
    system = smoke_system("design.scheme=no_irs", "scenario.irs=null")
    uav, theta, p, g0 = random_design(system, rng, 6)
    tol = 1e-3
    cert = certify_worst_case(system, uav, theta, p, g0, CertifySettings(tolerance_bps_hz=tol))
    region = JammerRegion.from_system(system)
    exact = system.rho / region.closest_distance_m(uav) ** 2
    np.testing.assert_allclose(cert.per_slot.worst_gain, exact, rtol=1e-9)
    assert cert.per_slot.converged and np.all(cert.per_slot.bracket_bps_hz <= tol)
    assert np.all(cert.per_slot.boxes_explored < 5000)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_every_reported_position_lies_in_the_region(irs):
    """The smoke baselines of both deployments (before the projection, most per-slot positions lay up to
    1.4e-14 m beyond the cap): every worst position satisfies the constraints exactly, and so with the
    region's tolerance."""
    system = smoke_system(f"scenario.irs.position_m={irs}", "scenario.jammer_radius_m=20")
    sol = baseline_solution(system)
    cert = certify_worst_case(system, sol.uav_m, sol.theta, sol.p_w, signal_gain(system, sol.uav_m, sol.theta))
    region = JammerRegion.from_system(system)
    x = np.concatenate([cert.per_slot.worst_jammer_m, cert.static.jammer_m[None]])
    assert np.all(region_excess_m(region, x) <= 0.0)
    assert np.all(region.admissible(x))


def test_seeds_just_outside_are_projected_or_refused(rng):
    """Without an IRS the worst position is the closest admissible point to the UAV, p*. A seed beyond it by
    5 tolerances (a larger gain) is refused; one beyond by half a tolerance is projected onto the cap."""
    system = smoke_system("design.scheme=no_irs", "scenario.irs=null")
    uav, theta, p, g0 = random_design(system, rng, 3)
    region = JammerRegion.from_system(system)
    closest = region.project_to_hemisphere(uav)
    normal = (closest - region.center_m) / region.radius_m
    for factor, accepted in ((5.0, False), (0.5, True)):
        seeds = closest + factor * ADMISSIBLE_TOL_M * normal
        assert region.admissible(seeds).tolist() == [accepted] * 3
        cert = certify_per_slot(system, uav, theta, p, g0, seed_points_m=seeds[:, None, :])
        assert np.all(region_excess_m(region, cert.worst_jammer_m) <= 0.0)
        np.testing.assert_allclose(cert.worst_jammer_m, closest, rtol=0, atol=ADMISSIBLE_TOL_M)
