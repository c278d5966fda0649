"""The exact (spherical-wave) gain and its box bound (irs_lib.evaluation.certify.exact): the point gain is the
channel model's, the bound holds on random boxes of random instances (near the elements, on the exclusion
spheres, across the hemisphere's base; L = 16 to 100; both cascade conventions) against dense samples refined
by local maximisation, it tends to the exact gain as the box shrinks, and the Taylor ingredients are right."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify.boxes import box_nearest_m
from irs_lib.evaluation.certify.exact import _R3, ExactGain, box_rows, element_geometry, phase_derivative_bounds
from irs_lib.evaluation.certify.gain_bound import ROUNDING_ALLOWANCE
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import box_maximum, deployment, element_box, random_box, random_design

CONVENTIONS = ("paper", "physical")


def exact_deployment(irs, lx, lz, convention="paper", *extra):
    """A smoke system under the exact channel model (its region: r_min from every element)."""
    return deployment(irs, lx, lz, "scenario.channel_model=exact", f"scenario.cascade_convention={convention}", *extra)


def _amplitude_scale(model, slot, x):
    """(a + sum_l |w_l| / d_l)^2 at the points: the scale of the rounding allowance, (P,)."""
    d_mu = np.linalg.norm(x - model.uav_m[slot], axis=1)
    geo = element_geometry(model, x)
    return (model.sqrt_rho / d_mu + np.einsum("pl,pl->p", np.abs(model.weights[slot]), np.abs(geo.e))) ** 2


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_point_gain_matches_the_channel_model(irs, convention, rng):
    """Within the rounding allowance the bounds carry (ROUNDING_ALLOWANCE of the amplitude sum squared)."""
    system = exact_deployment(irs, 7, 4, convention)
    uav, theta, _, _ = random_design(system, rng, 4)
    model = ExactGain.from_design(system, uav, theta)
    region = JammerRegion.from_system(system)
    pts = np.concatenate([region.sample_volume(60, rng), region.sample_exclusion_sphere(60, rng)])
    slot, x = np.repeat(np.arange(4), len(pts)), np.tile(pts, (4, 1))
    mine = model.gain(slot, x)
    ref = channel_gain(system, uav, theta, pts).ravel()
    assert np.all(np.abs(mine - ref) <= ROUNDING_ALLOWANCE * _amplitude_scale(model, slot, x))


def test_tiled_sums_match_the_gathered_ones(rng):
    """The static search's matrix-product path gives the same bounds and gradient as the per-pair one, both where
    a box holds most slots (one product over every slot) and where it holds one (a product per slot)."""
    system = exact_deployment(IRS_M, 6, 3)
    n = 8
    uav, theta, _, _ = random_design(system, rng, n)
    model = ExactGain.from_design(system, uav, theta)
    region = JammerRegion.from_system(system)
    lo = np.repeat(region.sample_volume(7, rng), n, axis=0) - 0.05
    hi = lo + 0.1
    slot = np.tile(np.arange(n), 7)
    b = model.box_bounds(slot, lo, hi, slots_tiled=True)
    for pairs in (np.arange(7 * n), np.r_[np.arange(3 * n), 3 * n + 7 * np.arange(4) % n + n * np.arange(4)]):
        a = model.box_bounds(slot[pairs], lo[pairs], hi[pairs])
        for name in ("ub", "ub_envelope", "ub_taylor", "g_centre", "hess_g"):
            np.testing.assert_allclose(getattr(b, name)[pairs], getattr(a, name), rtol=1e-12, err_msg=name)
        np.testing.assert_allclose(b.grad_g[pairs], a.grad_g, rtol=1e-10, atol=1e-12 * np.abs(a.grad_g).max())


def _assert_bound_holds(system, model, uav, theta, region, s, lo, hi, rng):
    """The bound of box [lo, hi] for slot s is at least the largest admissible gain found in it (dense
    samples refined by local maximisation); False when the box holds no admissible point."""
    def gain(pts):
        return channel_gain(system, uav[s:s + 1], theta[s:s + 1], pts)[0]

    found = box_maximum(gain, region, lo, hi, rng, uav[s])
    if found is None:
        return False
    bb = model.box_bounds(np.array([s]), lo[None], hi[None])
    slack = 1e-12 * bb.ub[0]
    assert found <= bb.ub[0]
    assert found <= bb.ub_envelope[0] + slack
    assert found <= bb.ub_taylor[0] + slack
    return True


@pytest.mark.slow
def _random_boxes(irs, convention, rng, n_systems: int, n_boxes: int, n_slots: int):
    """(system, region, uav, theta, model, slot, lo, hi) over n_systems random arrays of L = 16 to 100 elements with
    random designs of n_slots slots, n_boxes boxes each: in turn around a single element, a random box cut at the
    hemisphere's base plane, and one across it."""
    for _ in range(n_systems):
        lx, lz = rng.integers(4, 11, 2)
        system = exact_deployment(irs, lx, lz, convention)
        region = JammerRegion.from_system(system)
        uav, theta, _, _ = random_design(system, rng, n_slots)
        model = ExactGain.from_design(system, uav, theta)
        for k in range(n_boxes):
            s = int(rng.integers(n_slots))
            if k % 3 == 0:
                lo, hi = element_box(system, rng)
            else:
                lo, hi = random_box(region, rng, uav[s], cut_at_base=k % 3 == 1)
            yield system, region, uav, theta, model, s, lo, hi


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_box_bounds_hold_on_random_boxes(irs, convention):
    """Random arrays of L = 16 to 100 elements, random phases and UAV positions; boxes around volume, cap,
    exclusion-sphere and closest-point samples, boxes around single elements (half inside their balls) and
    boxes across the hemisphere's base plane."""
    rng = np.random.default_rng([17, int(irs == IRS_M), CONVENTIONS.index(convention)])
    checked = 0
    for system, region, uav, theta, model, s, lo, hi in _random_boxes(irs, convention, rng, 4, 15, 3):
        checked += _assert_bound_holds(system, model, uav, theta, region, s, lo, hi, rng)
    assert checked >= 35          # IRS-G lies outside the hemisphere: its element boxes hold no admissible point


def _phase_bounds(model, lo, hi):
    """phase_derivative_bounds of one box [lo, hi] as box_rows forms it: (m (L,), eps (L,))."""
    x0, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    radius = np.array([np.linalg.norm(half)])
    geo = element_geometry(model, x0[None])
    d_box = np.maximum(geo.d - radius[:, None], 0.0)
    m, eps = phase_derivative_bounds(model, x0[None], radius, geo, d_box, box_nearest_m(model.centre_m, lo[None],
                                                                                         hi[None]))
    return m[0], eps[0]


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_phase_derivative_bounds_hold_on_random_boxes(irs, rng):
    """Over the whole box, |u_l(x) - u_c(x)| <= eps_l and |t^T (H_l - H_c) t| <= m_l (H = (I - u u^T) / d, the
    Hessian of a distance; uniform points of the box, uniform unit t) for every element, on boxes near single
    elements and random boxes of L = 16 to 100; and eps_l tends to |u_l - u_c| at the centre as the box shrinks."""
    for _ in range(3):
        lx, lz = rng.integers(4, 11, 2)
        system = exact_deployment(irs, lx, lz)
        region = JammerRegion.from_system(system)
        uav, theta, _, _ = random_design(system, rng, 1)
        model = ExactGain.from_design(system, uav, theta)
        pos = model.centre_m + model.offsets_m
        for k in range(12):
            lo, hi = element_box(system, rng) if k % 2 else random_box(region, rng, uav[0], cut_at_base=False)
            m, eps = _phase_bounds(model, lo, hi)
            x = rng.uniform(lo, hi, (400, 3))
            t = rng.normal(size=(400, 3))
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            y_c = x - model.centre_m
            u_c = y_c / np.linalg.norm(y_c, axis=1, keepdims=True)
            y_l = x[:, None, :] - pos[None]
            d_l = np.linalg.norm(y_l, axis=-1)
            u_l = y_l / d_l[..., None]
            dev = np.linalg.norm(u_l - u_c[:, None, :], axis=-1)                            # (400, L)
            curv = ((1.0 - np.einsum("plk,pk->pl", u_l, t) ** 2) / d_l
                    - ((1.0 - np.einsum("pk,pk->p", u_c, t) ** 2) / np.linalg.norm(y_c, axis=1))[:, None])
            assert np.all(dev <= eps * (1.0 + 1e-12))
            assert np.all(np.abs(curv) <= m * (1.0 + 1e-12))
        x = region.sample_volume(3, rng)[1]
        dev0 = np.linalg.norm((x - pos) / np.linalg.norm(x - pos, axis=1, keepdims=True)
                              - (x - model.centre_m) / np.linalg.norm(x - model.centre_m), axis=1)
        _, eps = _phase_bounds(model, x - 1e-6, x + 1e-6)
        assert np.all(eps >= dev0) and np.all(eps <= dev0 * (1.0 + 1e-4) + 1e-9)


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_b_second_order_expansion_and_its_remainder(irs, convention, rng):
    """B's value, gradient and Hessian at a box centre (the box rows times a slot's weights) leave a remainder
    |B(x) - B0 - grad B . Delta - Delta^T Hess B Delta / 2| within the third-order bound of section 10.2 (the
    slot's largest |w_l| times the box's element sum) at uniform points and the corners of boxes near single
    elements, across the base plane and around the region's samples (half-widths 10^-3.5 to 3 m), L = 16 to 100;
    B(x) from the element geometry at x itself. (Measured: the largest remainder found is 0.14 of the bound.)"""
    for _, _, _, _, model, s, lo, hi in _random_boxes(irs, convention, rng, 3, 12, 2):
        br = box_rows(model, lo[None], hi[None])
        centre = br.rows[:, 0] @ model.weights[s]
        hess = np.empty((3, 3), dtype=complex)
        for v, (i, j) in zip(centre[4:], ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            hess[i, j] = hess[j, i] = v
        corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)], dtype=float)
        x = np.concatenate([rng.uniform(lo, hi, (500, 3)), lo + corners * (hi - lo)])
        delta = x - br.x0[0]
        b_x = element_geometry(model, x).e @ model.weights[s]
        taylor = centre[0] + delta @ centre[1:4] + 0.5 * np.einsum("pi,ij,pj->p", delta, hess, delta)
        bound = model.weight_max[s] * br.sums[_R3, 0]
        scale = model.weight_max[s] * br.sums[1, 0]                                    # sum |w_l| / d_l,B
        if not np.isfinite(bound):
            continue
        assert np.all(np.abs(b_x - taylor) <= bound * (1.0 + 1e-9) + 1e-12 * scale)


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_taylor_ingredients(irs, convention, rng):
    """The gradient at the centre matches central differences (step 1e-6 m: truncation ~ g''' h^2, rounding
    ~ 1e-16 g / h, both below 1e-5 of the gradient's scale), and the curvature bound exceeds second
    differences along random lines in the box."""
    system = exact_deployment(irs, 10, 10, convention)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = random_design(system, rng, 2)
    model = ExactGain.from_design(system, uav, theta)

    def g(pts):
        return channel_gain(system, uav[1:], theta[1:], pts)[0]

    starts = np.concatenate([region.sample_volume(3, rng)[1:], region.sample_exclusion_sphere(2, rng)])
    for x0 in starts:
        half = 0.05
        bb = model.box_bounds(np.array([1]), (x0 - half)[None], (x0 + half)[None])
        eps = 1e-6
        fd = [(g((x0 + eps * e)[None])[0] - g((x0 - eps * e)[None])[0]) / (2 * eps) for e in np.eye(3)]
        np.testing.assert_allclose(bb.grad_g[0], fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
        v = rng.normal(size=(100, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        y = x0 + rng.uniform(-0.9 * half, 0.9 * half, (100, 3))
        step = 1e-4
        gl = g(np.concatenate([y - step * v, y, y + step * v])).reshape(3, 100)
        second = np.abs(gl[0] - 2 * gl[1] + gl[2]) / step**2
        assert second.max() <= bb.hess_g[0]


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_bound_tends_to_the_gain_as_the_box_shrinks(irs, convention, rng):
    """ub / g(x) - 1 >= 0, never grows as the box shrinks onto an admissible point (interior, cap, exclusion
    sphere), and is below 1e-4 at half-width 1e-6 m (first order in the half-width)."""
    system = exact_deployment(irs, 10, 10, convention)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = random_design(system, rng, 1)
    model = ExactGain.from_design(system, uav, theta)
    points = np.concatenate([region.sample_volume(4, rng)[1:], region.sample_cap(2, rng),
                             region.sample_exclusion_sphere(2, rng)])
    for x in points:
        g = channel_gain(system, uav, theta, x[None])[0, 0]
        excess = []
        for half in (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
            ub = model.box_bounds(np.array([0]), (x - half)[None], (x + half)[None]).ub[0]
            excess.append(ub / g - 1.0)
        excess = np.array(excess)
        assert np.all(excess >= 0.0)
        assert np.all(np.diff(excess) <= 1e-12)
        assert excess[-1] < 1e-4 and excess[-1] < 1e-2 * excess[0]


def test_a_region_that_reaches_an_element_is_refused(rng):
    """IRS-M's 10 x 10 array with one ball about the reference element only: the far elements are
    admissible, the exact gain is unbounded there, and the bound refuses naming the setting."""
    system = replace(deployment(IRS_M, 10, 10), channel_model="exact")
    assert system.jammer_exclusion == "reference_element"
    uav, theta, _, _ = random_design(system, rng, 2)
    with pytest.raises(ConfigError, match="jammer_exclusion"):
        ExactGain.from_design(system, uav, theta)
