"""Both certificates of one design (irs_lib.evaluation.certify.worst_case): the ordering holds, and the edge
cases (D_m = 0, no IRS) are exact."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.evaluation.certify import CertifySettings, certify_worst_case
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import deployment, random_design, smoke_system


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
