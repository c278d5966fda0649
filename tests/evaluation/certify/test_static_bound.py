"""The static lower bounds on the average rate over a box (irs_lib.evaluation.certify.static_bound)."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.evaluation.certify.far_field import FarFieldGain
from irs_lib.evaluation.certify.rates import SlotRates
from irs_lib.evaluation.certify.static_bound import static_box_bounds
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import deployment, random_box, random_design, rates_of, samples_in_box


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_static_box_lower_bound_holds(irs, rng):
    system = deployment(irs, 5, 5)
    region = JammerRegion.from_system(system)
    uav, theta, p, g0 = random_design(system, rng, 4)
    model = FarFieldGain.from_design(system, uav, theta)
    rates = SlotRates(p * g0, system.jammer_power_w, system.noise_w)
    for _ in range(15):
        lo, hi = random_box(region, rng, uav[int(rng.integers(4))])
        pts = samples_in_box(region, lo, hi, rng, 2000)
        if len(pts) == 0:
            continue
        lb, lb_env, lb_taylor, value, point = static_box_bounds(model, rates, lo[None], hi[None])
        avg = rates_of(system, p, g0, channel_gain(system, uav, theta, pts)).mean(axis=0)
        assert lb_env[0] <= avg.min() + 1e-12 and lb_taylor[0] <= avg.min() + 1e-12 and lb[0] <= avg.min() + 1e-12
        if np.isfinite(value[0]):
            assert region.admissible(point)[0]
