"""The far-field limit: with every node 10^3 times as far from the IRS as in the paper's geometry (the array,
the wavelength and the jammer's uncertainty radius unchanged), the exact channel is the far-field one to far
below 1e-6, so one design's gains and its certified worst-case rates under the two models agree to 1e-6
relative. A sign or phase-reference slip in either model's gain or bound would break it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from irs_lib.evaluation.certify import CertifySettings, certify_worst_case
from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import deployment, random_design

SCALE = 1e3
TOL = 1e-7          # the certificates' bracket (bit/s/Hz): each found rate lies within TOL of its true minimum


def _far(system, points_m):
    """Positions moved SCALE times as far from the IRS reference element."""
    r = np.asarray(system.irs_m, dtype=float)
    return r + SCALE * (np.asarray(points_m, dtype=float) - r)


@pytest.mark.parametrize("convention", ["paper", "physical"])
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_exact_and_far_field_agree_far_from_the_array(irs, convention):
    near = deployment(irs, 3, 3, "scenario.jammer_radius_m=5", f"scenario.cascade_convention={convention}")
    far_field = replace(near, gn_m=_far(near, near.gn_m), jammer_center_m=_far(near, near.jammer_center_m))
    exact = with_channel_model(far_field, "exact")
    rng = np.random.default_rng(3)
    uav, theta, p, _ = random_design(near, rng, 3)
    uav = _far(near, uav)
    region = JammerRegion.from_system(exact)
    assert region.closest_irs_distance_m() > 1e3                 # neither region's balls reach the hemisphere
    pts = np.concatenate([region.sample_volume(200, rng), region.sample_cap(100, rng)])
    for tx in (pts, far_field.gn_m):
        np.testing.assert_allclose(channel_gain(exact, uav, theta, tx), channel_gain(far_field, uav, theta, tx),
                                   rtol=1e-6)
    certs = []
    for system in (far_field, exact):
        g0 = signal_gain(system, uav, theta)
        cert = certify_worst_case(system, uav, theta, p, g0, CertifySettings(tolerance_bps_hz=TOL))
        assert cert.per_slot.converged and cert.static.converged
        certs.append(cert)
    a, b = certs
    # each found rate is within TOL of its model's minimum, and the minima differ by far less than 1e-6
    np.testing.assert_allclose(b.per_slot.worst_rate_bps_hz, a.per_slot.worst_rate_bps_hz, rtol=1e-6)
    np.testing.assert_allclose(b.per_slot.rate_lower_bound_bps_hz, a.per_slot.rate_lower_bound_bps_hz, rtol=1e-6)
    np.testing.assert_allclose(b.static.worst_rate_bps_hz, a.static.worst_rate_bps_hz, rtol=1e-6)
    np.testing.assert_allclose(b.static.rate_lower_bound_bps_hz, a.static.rate_lower_bound_bps_hz, rtol=1e-6)
    assert np.all(a.per_slot.worst_rate_bps_hz > 0.1)            # rates of the order of the paper's, not ~0
