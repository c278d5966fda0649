"""Both searches under every channel model (far field, exact) and cascade convention (paper, physical) on the
small case: the certified lower bound never exceeds the worst rate of a brute-force grid, the bracket is
within the tolerance, and the reported positions are admissible with the gains the channel model gives
there. The search reads the model and the convention from the system alone."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from irs_lib.evaluation.certify import CertifySettings, certify_per_slot, certify_static, certify_worst_case
from irs_lib.evaluation.certify.exact import ExactGain
from irs_lib.evaluation.certify.far_field import FarFieldGain
from irs_lib.evaluation.certify.problem import gain_bound_for
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.evaluation.certify.cases import model_case, rates_of, region_excess_m

TOL = 1e-3


def test_per_slot_agrees_with_brute_force(any_model_case):
    (model, convention), (system, design, grid, rates) = any_model_case
    assert (system.channel_model, system.cascade_convention) == (model, convention)
    cert = certify_per_slot(system, *design, CertifySettings(tolerance_bps_hz=TOL))
    grid_worst = rates.min(axis=1)
    assert cert.converged and np.all(cert.bracket_bps_hz <= TOL)
    assert np.all(cert.rate_lower_bound_bps_hz <= grid_worst + 1e-12)     # the bound holds
    assert np.all(cert.worst_rate_bps_hz <= grid_worst + TOL)             # the search found the worst
    region = JammerRegion.from_system(system)
    assert np.all(region_excess_m(region, cert.worst_jammer_m) <= 0.0)
    uav, theta, _, _ = design
    g_at = np.array([channel_gain(system, uav[n:n + 1], theta[n:n + 1], cert.worst_jammer_m[n:n + 1])[0, 0]
                     for n in range(3)])
    np.testing.assert_allclose(g_at, cert.worst_gain, rtol=1e-9)
    assert np.all(cert.gain_upper_bound >= cert.worst_gain)


def test_static_agrees_with_brute_force(any_model_case):
    _, (system, design, grid, rates) = any_model_case
    cert = certify_static(system, *design, CertifySettings(tolerance_bps_hz=TOL))
    grid_worst = rates.mean(axis=0).min()
    assert cert.converged and cert.bracket_bps_hz <= TOL
    assert cert.rate_lower_bound_bps_hz <= grid_worst + 1e-12
    assert cert.worst_rate_bps_hz <= grid_worst + TOL
    assert JammerRegion.from_system(system).admissible(cert.jammer_m[None])[0]
    uav, theta, p, g0 = design
    at = rates_of(system, p, g0, channel_gain(system, uav, theta, cert.jammer_m[None])).mean()
    np.testing.assert_allclose(at, cert.worst_rate_bps_hz, rtol=1e-9)


def test_the_ordering_holds(any_model_case):
    _, (system, design, _, _) = any_model_case
    cert = certify_worst_case(system, *design, CertifySettings(tolerance_bps_hz=TOL))
    ps, st = cert.per_slot, cert.static
    assert np.all(ps.rate_lower_bound_bps_hz <= ps.worst_rate_bps_hz)
    assert ps.mean_rate_lower_bound_bps_hz <= ps.mean_worst_rate_bps_hz <= st.worst_rate_bps_hz


@pytest.mark.parametrize("model, cls", [("far_field", FarFieldGain), ("exact", ExactGain)])
@pytest.mark.parametrize("convention, sign", [("paper", 1.0), ("physical", -1.0)])
def test_the_bound_follows_the_system(model, cls, convention, sign):
    """gain_bound_for picks the channel model's bound with the convention's sign."""
    system, (uav, theta, _, _), _, _ = model_case((model, convention))
    bound = gain_bound_for(system, uav, theta)
    assert isinstance(bound, cls) and bound.sign == sign


def test_the_convention_changes_the_certified_worst_case(any_model_case):
    """The same design under the other convention (far field: the paper's and the physical one differ in the
    jammer's reflected phase) gives another certified worst case: the bound is not the paper's for both."""
    (_, convention), (system, design, _, _) = any_model_case
    other = replace(system, cascade_convention="physical" if convention == "paper" else "paper")
    a = certify_per_slot(system, *design, CertifySettings(tolerance_bps_hz=TOL))
    b = certify_per_slot(other, *design, CertifySettings(tolerance_bps_hz=TOL))
    assert np.any(np.abs(a.worst_rate_bps_hz - b.worst_rate_bps_hz) > 2 * TOL)
