"""Certified worst cases with two jammers against brute force over the product of their regions (L = 4, 3 slots).

Per slot the worst interference separates (sum over jammers of each one's max), so the grid's per-slot minimum
of the rate is r_n(sum_k p_k max_grid g_k,n): an attained value, hence >= the certified lower bound; and the
certified worst (an attained value within the tolerance of the lower bound) is <= it + tolerance. The static
worst does not separate: the grid minimum over (a sample of) the product of the two grids is >= the certified
static lower bound, and the certified static worst is attained at its reported pair of positions."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.evaluation.certify import CertifySettings
from irs_lib.evaluation.certify.several import certify_several
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from tests.evaluation.certify.cases import SMALL, random_design, smoke_system

SECOND = "{center_m: [251.5, 51.0, 0.0], radius_m: 1.0, power_dbm: 27.0}"
TOL = 1e-3


def _grid(region, rng, step=0.03, n_surface=6000):
    r = region.radius_m
    ax = np.arange(-r, r + 1e-9, step)
    gx, gy, gz = np.meshgrid(ax, ax, ax[ax >= 0], indexing="ij")
    grid = region.center_m + np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=-1)
    surf = [region.sample_cap(n_surface, rng), region.sample_base(n_surface, rng),
            region.sample_exclusion_sphere(n_surface, rng)]
    return np.concatenate([grid[region.admissible(grid)]] + surf)


@pytest.fixture(scope="module")
def two_jammers():
    first = "{center_m: [250.0, 50.0, 0.0], radius_m: 1.5, power_dbm: 30.0}"
    system = smoke_system(*SMALL, f"scenario.jammers=[{first}, {SECOND}]")
    assert system.n_jammers == 2
    rng = np.random.default_rng(7)
    uav, theta, p, g0 = random_design(system, rng, 3)
    views = system.jammer_views()
    grids = [_grid(JammerRegion.from_system(v), rng) for v in views]
    gains = [channel_gain(v, uav, theta, g) for v, g in zip(views, grids)]                 # (3, M_k) each
    cert = certify_several(system, uav, theta, p, g0, CertifySettings(tolerance_bps_hz=TOL, max_boxes_static=200_000))
    return system, (uav, theta, p, g0), grids, gains, cert


def test_per_slot_bracket_contains_the_product_grid_minimum(two_jammers):
    system, (uav, theta, p, g0), grids, gains, cert = two_jammers
    powers = system.jammer_powers_w
    interference = sum(pk * g.max(axis=1) for pk, g in zip(powers, gains))               # separable worst
    grid_min = slot_rates_bps_hz(p, g0, interference, 1.0, system.noise_w)
    ps = cert.per_slot
    assert ps.converged and np.all(ps.bracket_bps_hz <= TOL)
    assert np.all(ps.rate_lower_bound_bps_hz <= grid_min + 1e-12)                          # certified lower bound
    assert np.all(ps.worst_rate_bps_hz <= grid_min + TOL)                                  # within the tolerance
    # the reported worst is attained: the jammers at their reported positions give it
    views = system.jammer_views()
    attained = sum(pk * channel_gain(v, uav, theta, cert.slot_worst_jammers_m[k][:, None, :])[:, 0]
                   for k, (pk, v) in enumerate(zip(powers, views)))
    assert np.allclose(slot_rates_bps_hz(p, g0, attained, 1.0, system.noise_w), ps.worst_rate_bps_hz, rtol=1e-9)
    # each jammer's own search ran to tol / K
    assert all(c.tolerance_bps_hz == TOL / 2 for c in cert.per_jammer)


def test_per_slot_sum_is_tighter_than_any_single_jammer(two_jammers):
    """The summed worst case is below each jammer's worst case alone (the other jammer adds interference)."""
    system, (uav, theta, p, g0), _, _, cert = two_jammers
    for k, (c, v) in enumerate(zip(cert.per_jammer, system.jammer_views())):
        alone = slot_rates_bps_hz(p, g0, c.worst_gain, v.jammer_power_w, system.noise_w)
        assert np.all(cert.per_slot.worst_rate_bps_hz < alone)


def test_static_bracket_is_valid_against_a_product_grid(two_jammers):
    system, (uav, theta, p, g0), grids, gains, cert = two_jammers
    rng = np.random.default_rng(3)
    powers = system.jammer_powers_w
    # a sample of each grid plus each slot's grid maximisers (where the static worst lies near)
    picks = [np.unique(np.concatenate([rng.choice(g.shape[1], 1500, replace=False), np.argmax(g, axis=1)]))
             for g in gains]
    g1, g2 = (g[:, i] for g, i in zip(gains, picks))                                      # (3, m1), (3, m2)
    interference = powers[0] * g1[:, :, None] + powers[1] * g2[:, None, :]                # (3, m1, m2)
    mean = slot_rates_bps_hz(p[:, None, None], g0[:, None, None], interference, 1.0, system.noise_w).mean(axis=0)
    grid_min = float(mean.min())
    st = cert.static
    assert st.rate_lower_bound_bps_hz <= grid_min + 1e-12
    assert st.rate_lower_bound_bps_hz <= st.worst_rate_bps_hz
    if st.converged:
        assert st.worst_rate_bps_hz <= grid_min + TOL
    # attained at the reported pair, and consistent with the per-slot certificate
    views = system.jammer_views()
    at = sum(pk * channel_gain(v, uav, theta, cert.static_jammers_m[k][None, :])[:, 0]
             for k, (pk, v) in enumerate(zip(powers, views)))
    assert np.mean(slot_rates_bps_hz(p, g0, at, 1.0, system.noise_w)) == pytest.approx(st.worst_rate_bps_hz, rel=1e-9)
    assert cert.per_slot.mean_rate_lower_bound_bps_hz <= cert.per_slot.mean_worst_rate_bps_hz <= st.worst_rate_bps_hz
    for k, v in enumerate(views):
        assert JammerRegion.from_system(v).admissible(cert.static_jammers_m[k][None, :])[0]


def test_static_budget_end_keeps_a_valid_bracket(two_jammers):
    """A tiny box budget: converged False, the bracket still valid (below the grid's minimum)."""
    system, (uav, theta, p, g0), grids, gains, _ = two_jammers
    cert = certify_several(system, uav, theta, p, g0, CertifySettings(tolerance_bps_hz=1e-6, max_boxes_static=100))
    st = cert.static
    assert not st.converged
    powers = system.jammer_powers_w
    interference = powers[0] * gains[0][:, :400, None] + powers[1] * gains[1][:, None, :400]
    mean = slot_rates_bps_hz(p[:, None, None], g0[:, None, None], interference, 1.0, system.noise_w).mean(axis=0)
    assert st.rate_lower_bound_bps_hz <= float(mean.min()) + 1e-12 <= st.worst_rate_bps_hz + 1.0
