"""The far-field gain and its box bound (irs_lib.evaluation.certify.far_field): the point gain is the channel
model's, the bounds hold on random boxes and tighten as the boxes shrink, the Taylor ingredients are right."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.evaluation.certify.boxes import project_admissible
from irs_lib.evaluation.certify.far_field import FarFieldGain, point_terms
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M
from tests.evaluation.certify.cases import deployment, random_box, random_design, samples_in_box


def _assert_bounds_hold(system, model, uav, theta, region, s, lo, hi, rng):
    pts = samples_in_box(region, lo, hi, rng, 3000)
    closest, ok = project_admissible(region, uav[s][None])
    if ok[0] and np.all((closest[0] >= lo) & (closest[0] <= hi)):
        pts = np.concatenate([pts, closest])
    if len(pts) == 0:
        return False
    bb = model.box_bounds(np.array([s]), lo[None], hi[None])
    g = channel_gain(system, uav[s:s + 1], theta[s:s + 1], pts)[0]
    slack = 1e-12 * bb.ub[0]
    assert g.max() <= bb.ub[0]
    assert g.max() <= bb.ub_envelope[0] + slack
    assert g.max() <= bb.ub_taylor[0] + slack
    return True


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_point_gain_matches_the_channel_model(irs, rng):
    system = deployment(irs, 7, 4)
    uav, theta, _, _ = random_design(system, rng, 4)
    model = FarFieldGain.from_design(system, uav, theta)
    pts = JammerRegion.from_system(system).sample_volume(60, rng)
    slot, x = np.repeat(np.arange(4), 60), np.tile(pts, (4, 1))
    mine = model.gain(slot, x).reshape(4, 60)
    np.testing.assert_allclose(mine, channel_gain(system, uav, theta, pts), rtol=1e-9)


def test_tiled_array_factor_matches_the_gathered_one(rng):
    """The static search's matrix-product path gives the same array factor and gradient."""
    system = deployment(IRS_M, 6, 3)
    uav, theta, _, _ = random_design(system, rng, 5)
    model = FarFieldGain.from_design(system, uav, theta)
    x = np.repeat(JammerRegion.from_system(system).sample_volume(7, rng), 5, axis=0)
    slot = np.tile(np.arange(5), 7)
    a = point_terms(model, slot, x, gradient=True)
    b = point_terms(model, slot, x, gradient=True, slots_tiled=True)
    np.testing.assert_allclose(b.af, a.af, rtol=1e-12, atol=1e-15 * np.abs(a.af).max())
    np.testing.assert_allclose(b.af_grad, a.af_grad, rtol=1e-12, atol=1e-15 * np.abs(a.af_grad).max())


@pytest.mark.parametrize("fill", [0.9, 0.1])
def test_shared_boxes_give_the_pairs_own_bounds(fill, rng):
    """box_bounds_shared (each box's terms once, the pairs taken from the whole (slot, box) product where they
    fill at least half of it, else slot by slot) equals box_bounds of the same pairs to rounding, far below
    the bound's own allowance (ROUNDING_ALLOWANCE = 1e-11 relative)."""
    system = deployment(IRS_M, 6, 4)
    n = 12
    uav, theta, _, _ = random_design(system, rng, n)
    model = FarFieldGain.from_design(system, uav, theta)
    region = JammerRegion.from_system(system)
    boxes = [random_box(region, rng, uav[int(rng.integers(n))]) for _ in range(40)]
    lo, hi = np.array([b[0] for b in boxes]), np.array([b[1] for b in boxes])
    active = rng.random((40, n)) < fill
    bb, box, slot = model.box_bounds_shared(lo, hi, active)
    assert np.array_equal(np.sort(box * n + slot), np.flatnonzero(active.ravel()))      # every active pair once
    _assert_same_bounds(bb, model.box_bounds(slot, lo[box], hi[box]))


def test_tiled_pairs_give_the_pairs_own_bounds(rng):
    """box_bounds with slots_tiled (the static search's pairs: every slot of each box, box-major; each box's own
    terms once) equals box_bounds of the same pairs one by one, to rounding (as above)."""
    system = deployment(IRS_M, 6, 4)
    n, b = 12, 30
    uav, theta, _, _ = random_design(system, rng, n)
    model = FarFieldGain.from_design(system, uav, theta)
    region = JammerRegion.from_system(system)
    boxes = [random_box(region, rng, uav[int(rng.integers(n))]) for _ in range(b)]
    lo, hi = np.repeat([x[0] for x in boxes], n, axis=0), np.repeat([x[1] for x in boxes], n, axis=0)
    slot = np.tile(np.arange(n), b)
    _assert_same_bounds(model.box_bounds(slot, lo, hi, slots_tiled=True),
                        model.box_bounds(slot, lo, hi, slots_tiled=False))


def _assert_same_bounds(bb, ref):
    """Two BoxBounds of the same pairs agree to 1e-12 relative (the same infinities, the same points)."""
    for name in ("ub", "ub_envelope", "ub_taylor", "g_centre", "hess_g", "g_point"):
        a, b = getattr(bb, name), getattr(ref, name)
        assert np.array_equal(np.isfinite(a), np.isfinite(b)), name
        np.testing.assert_allclose(a[np.isfinite(b)], b[np.isfinite(b)], rtol=1e-12, err_msg=name)
    np.testing.assert_allclose(bb.grad_g, ref.grad_g, rtol=1e-12, atol=1e-12 * np.abs(ref.grad_g).max())
    np.testing.assert_array_equal(bb.point_m, ref.point_m)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_box_bounds_hold_on_random_boxes(irs):
    """Both the envelope and the Taylor bound (and so their minimum) exceed the gain at dense admissible
    samples of random boxes, for random arrays up to L = 100, random phases and UAV positions."""
    rng = np.random.default_rng(7 if irs == IRS_G else 8)
    checked = 0
    for _ in range(6):
        lx, lz = rng.integers(1, 11, 2)
        system = deployment(irs, lx, lz)
        region = JammerRegion.from_system(system)
        uav, theta, _, _ = random_design(system, rng, 3)
        model = FarFieldGain.from_design(system, uav, theta)
        for _ in range(16):
            s = int(rng.integers(3))
            lo, hi = random_box(region, rng, uav[s])
            checked += _assert_bounds_hold(system, model, uav, theta, region, s, lo, hi, rng)
    assert checked > 60


def test_envelope_bound_where_the_reflection_dominates():
    """IRS-M with a 10 x 10 array: boxes on the exclusion sphere, where the array factor's variation
    over the box (value, gradient and curvature terms) decides the bound."""
    rng = np.random.default_rng(11)
    system = deployment(IRS_M, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = random_design(system, rng, 4)
    model = FarFieldGain.from_design(system, uav, theta)
    for centre in region.sample_exclusion_sphere(40, rng):
        half = 10.0 ** rng.uniform(-2.0, -0.5)
        s = int(rng.integers(4))
        _assert_bounds_hold(system, model, uav, theta, region, s, centre - half, centre + half, rng)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_taylor_ingredients(irs, rng):
    """The gradient at the centre matches finite differences and the curvature bound exceeds second
    differences along random lines in the box."""
    system = deployment(irs, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = random_design(system, rng, 2)
    model = FarFieldGain.from_design(system, uav, theta)
    for _ in range(4):
        x0 = region.sample_volume(2, rng)[1]
        half = 0.05
        bb = model.box_bounds(np.array([1]), (x0 - half)[None], (x0 + half)[None])
        eps = 1e-6
        fd = [(channel_gain(system, uav[1:], theta[1:], (x0 + eps * e)[None])[0, 0]
               - channel_gain(system, uav[1:], theta[1:], (x0 - eps * e)[None])[0, 0]) / (2 * eps) for e in np.eye(3)]
        np.testing.assert_allclose(bb.grad_g[0], fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max())
        v = rng.normal(size=(100, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        y = x0 + rng.uniform(-0.9 * half, 0.9 * half, (100, 3))
        step = 1e-4
        g = channel_gain(system, uav[1:], theta[1:], np.concatenate([y - step * v, y, y + step * v]))[0].reshape(3, 100)
        second = np.abs(g[0] - 2 * g[1] + g[2]) / step**2
        assert second.max() <= bb.hess_g[0]


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_bound_tightens_as_the_box_shrinks(irs, rng):
    """ub / g(x) -> 1 for boxes shrinking onto admissible points (interior and boundary ones)."""
    system = deployment(irs, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = random_design(system, rng, 1)
    model = FarFieldGain.from_design(system, uav, theta)
    points = np.concatenate([region.sample_volume(4, rng)[1:], region.sample_cap(2, rng),
                             region.sample_exclusion_sphere(2, rng)])
    for x in points:
        g = channel_gain(system, uav, theta, x[None])[0, 0]
        excess = []
        for half in (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5):
            ub = model.box_bounds(np.array([0]), (x - half)[None], (x + half)[None]).ub[0]
            excess.append(ub / g - 1.0)
        assert np.all(np.array(excess) >= 0.0)
        assert excess[-1] < 1e-3 and excess[-1] < excess[0]
        assert np.all(np.diff(excess) <= 1e-12)
