"""The static search (irs_lib.evaluation.certify.static): it agrees with brute force and reports an exhausted
budget."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify import CertifySettings, certify_static
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.evaluation.certify.cases import rates_of


def test_static_agrees_with_brute_force(small_case):
    system, design, grid, rates = small_case
    tol = 1e-3
    cert = certify_static(system, *design, CertifySettings(tolerance_bps_hz=tol))
    grid_worst = rates.mean(axis=0).min()
    assert cert.converged and cert.bracket_bps_hz <= tol
    assert cert.rate_lower_bound_bps_hz <= grid_worst + 1e-12
    assert cert.worst_rate_bps_hz <= grid_worst + tol
    assert JammerRegion.from_system(system).admissible(cert.jammer_m[None])[0]
    uav, theta, p, g0 = design
    at = rates_of(system, p, g0, channel_gain(system, uav, theta, cert.jammer_m[None])).mean()
    np.testing.assert_allclose(at, cert.worst_rate_bps_hz, rtol=1e-9)


def test_budget_exhaustion_is_reported(small_case):
    system, design, _, rates = small_case
    st = certify_static(system, *design, CertifySettings(tolerance_bps_hz=1e-6, max_boxes_static=300))
    assert not st.converged and st.bracket_bps_hz > 1e-6
    assert st.boxes_explored <= 300
    assert st.rate_lower_bound_bps_hz <= rates.mean(axis=0).min() + 1e-12


def test_static_seeds_must_be_positions(small_case):
    system, design, _, _ = small_case
    with pytest.raises(ConfigError, match="seed_points_m"):
        certify_static(system, *design, seed_points_m=np.zeros((2, 4, 3)))
