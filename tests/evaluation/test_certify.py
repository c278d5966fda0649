"""The certified worst case (irs_lib.evaluation.certify): the box bounds hold and tighten, the branch and bound
agrees with brute force, and the edge cases (D_m = 0, no IRS, budget) are explicit."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError, IrsLibError
from irs_lib.evaluation import certify as C
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from tests.conftest import IRS_G, IRS_M, PARAMS


def _system(*overrides: str):
    return resolve(load_params(PARAMS / "smoke.yaml", list(overrides)))


def _deployment(irs, lx, lz, *extra):
    return _system(f"scenario.irs.position_m=[{irs[0]},{irs[1]},{irs[2]}]", f"scenario.irs.lx={lx}",
                   f"scenario.irs.lz={lz}", "scenario.jammer_radius_m=20", *extra)


def _design(system, rng, n_slots):
    """Random UAV positions at the flight height, random phases, p_avg and the true g0."""
    uav = np.column_stack([rng.uniform(0, 400, n_slots), rng.uniform(0, 200, n_slots), np.full(n_slots, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, (n_slots, system.n_elements))
    p = np.full(n_slots, system.p_avg_w)
    return uav, theta, p, signal_gain(system, uav, theta)


def _rates(system, p, g0, gains):
    """Rates for gains of shape (N, M)."""
    return slot_rates_bps_hz(p[:, None], g0[:, None], gains, system.jammer_power_w, system.noise_w)


def _samples_in_box(region, lo, hi, rng, n):
    """Admissible points of the box: uniform ones plus their projections onto the region's boundary
    (where the maxima sit), kept if they lie in the box."""
    pts = rng.uniform(lo, hi, (n, 3))
    proj, ok = C._project_admissible(region, pts)
    pts = np.concatenate([pts, proj[ok]])
    inside = np.all((pts >= lo - 1e-12) & (pts <= hi + 1e-12), axis=1)
    return pts[inside & region.admissible(pts)]


def _random_box(region, rng, uav_m):
    """A random box near the region: around a volume, cap or exclusion-sphere sample, or around the
    UAV's closest admissible point (where the direct term peaks), half-widths 10^-3.5 .. 10^0.5 m."""
    kind = rng.integers(4)
    sphere = region.sample_exclusion_sphere(1, rng)
    if kind == 1:
        centre = region.sample_cap(1, rng)[0]
    elif kind == 2 and len(sphere):
        centre = sphere[0]
    elif kind == 3:
        centre = C._project_admissible(region, uav_m[None])[0][0]
    else:
        centre = region.sample_volume(2, rng)[1]
    half = 10.0 ** rng.uniform(-3.5, 0.5, 3)
    lo = np.maximum(centre - half, region.center_m - np.array([region.radius_m, region.radius_m, 0.0]))
    return lo, centre + half


def _assert_bounds_hold(system, model, uav, theta, region, s, lo, hi, rng):
    pts = _samples_in_box(region, lo, hi, rng, 3000)
    closest, ok = C._project_admissible(region, uav[s][None])
    if ok[0] and np.all((closest[0] >= lo) & (closest[0] <= hi)):
        pts = np.concatenate([pts, closest])
    if len(pts) == 0:
        return False
    bb = C._box_bounds(model, np.array([s]), lo[None], hi[None])
    g = channel_gain(system, uav[s:s + 1], theta[s:s + 1], pts)[0]
    slack = 1e-12 * bb.ub[0]
    assert g.max() <= bb.ub[0]
    assert g.max() <= bb.ub_envelope[0] + slack
    assert g.max() <= bb.ub_taylor[0] + slack
    return True


# ---------------------------------------------------------------------------------------------
# the model and the box bounds
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_point_gain_matches_the_channel_model(irs, rng):
    system = _deployment(irs, 7, 4)
    uav, theta, _, _ = _design(system, rng, 4)
    model = C._build_model(system, uav, theta)
    pts = JammerRegion.from_system(system).sample_volume(60, rng)
    slot, x = np.repeat(np.arange(4), 60), np.tile(pts, (4, 1))
    mine = C._point_terms(model, slot, x, gradient=False).gain(model).reshape(4, 60)
    np.testing.assert_allclose(mine, channel_gain(system, uav, theta, pts), rtol=1e-9)


def test_tiled_array_factor_matches_the_gathered_one(rng):
    """The static search's matrix-product path gives the same array factor and gradient."""
    system = _deployment(IRS_M, 6, 3)
    uav, theta, _, _ = _design(system, rng, 5)
    model = C._build_model(system, uav, theta)
    x = np.repeat(JammerRegion.from_system(system).sample_volume(7, rng), 5, axis=0)
    slot = np.tile(np.arange(5), 7)
    a = C._point_terms(model, slot, x, gradient=True)
    b = C._point_terms(model, slot, x, gradient=True, slots_tiled=True)
    np.testing.assert_allclose(b.af, a.af, rtol=1e-12, atol=1e-15 * np.abs(a.af).max())
    np.testing.assert_allclose(b.af_grad, a.af_grad, rtol=1e-12, atol=1e-15 * np.abs(a.af_grad).max())


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_box_bounds_hold_on_random_boxes(irs):
    """Both the envelope and the Taylor bound (and so their minimum) exceed the gain at dense admissible
    samples of random boxes, for random arrays up to L = 100, random phases and UAV positions."""
    rng = np.random.default_rng(7 if irs == IRS_G else 8)
    checked = 0
    for _ in range(6):
        lx, lz = rng.integers(1, 11, 2)
        system = _deployment(irs, lx, lz)
        region = JammerRegion.from_system(system)
        uav, theta, _, _ = _design(system, rng, 3)
        model = C._build_model(system, uav, theta)
        for _ in range(16):
            s = int(rng.integers(3))
            lo, hi = _random_box(region, rng, uav[s])
            checked += _assert_bounds_hold(system, model, uav, theta, region, s, lo, hi, rng)
    assert checked > 60


def test_envelope_bound_where_the_reflection_dominates():
    """IRS-M with a 10 x 10 array: boxes on the exclusion sphere, where the array factor's variation
    over the box (value, gradient and curvature terms) decides the bound."""
    rng = np.random.default_rng(11)
    system = _deployment(IRS_M, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = _design(system, rng, 4)
    model = C._build_model(system, uav, theta)
    for centre in region.sample_exclusion_sphere(40, rng):
        half = 10.0 ** rng.uniform(-2.0, -0.5)
        s = int(rng.integers(4))
        _assert_bounds_hold(system, model, uav, theta, region, s, centre - half, centre + half, rng)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_taylor_ingredients(irs, rng):
    """The gradient at the centre matches finite differences and the curvature bound exceeds second
    differences along random lines in the box."""
    system = _deployment(irs, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = _design(system, rng, 2)
    model = C._build_model(system, uav, theta)
    for _ in range(4):
        x0 = region.sample_volume(2, rng)[1]
        half = 0.05
        bb = C._box_bounds(model, np.array([1]), (x0 - half)[None], (x0 + half)[None])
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
    system = _deployment(irs, 10, 10)
    region = JammerRegion.from_system(system)
    uav, theta, _, _ = _design(system, rng, 1)
    model = C._build_model(system, uav, theta)
    points = np.concatenate([region.sample_volume(4, rng)[1:], region.sample_cap(2, rng), region.sample_exclusion_sphere(2, rng)])
    for x in points:
        g = channel_gain(system, uav, theta, x[None])[0, 0]
        excess = []
        for half in (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5):
            ub = C._box_bounds(model, np.array([0]), (x - half)[None], (x + half)[None]).ub[0]
            excess.append(ub / g - 1.0)
        assert np.all(np.array(excess) >= 0.0)
        assert excess[-1] < 1e-3 and excess[-1] < excess[0]
        assert np.all(np.diff(excess) <= 1e-12)


@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_static_box_lower_bound_holds(irs, rng):
    system = _deployment(irs, 5, 5)
    region = JammerRegion.from_system(system)
    uav, theta, p, g0 = _design(system, rng, 4)
    model = C._build_model(system, uav, theta)
    rates = C._Rates(p * g0, system.jammer_power_w, system.noise_w)
    for _ in range(15):
        lo, hi = _random_box(region, rng, uav[int(rng.integers(4))])
        pts = _samples_in_box(region, lo, hi, rng, 2000)
        if len(pts) == 0:
            continue
        lb, lb_env, lb_taylor, value, point = C._static_box_bounds(model, rates, lo[None], hi[None])
        avg = _rates(system, p, g0, channel_gain(system, uav, theta, pts)).mean(axis=0)
        assert lb_env[0] <= avg.min() + 1e-12 and lb_taylor[0] <= avg.min() + 1e-12 and lb[0] <= avg.min() + 1e-12
        if np.isfinite(value[0]):
            assert region.admissible(point)[0]


# ---------------------------------------------------------------------------------------------
# branch and bound against brute force
# ---------------------------------------------------------------------------------------------
SMALL = ("scenario.irs.position_m=[250.8,50.0,0.5]", "scenario.irs.lx=2", "scenario.irs.lz=2",
         "scenario.jammer_radius_m=1.5", "evaluation.jammer_irs_min_distance_m=0.4")


@pytest.fixture(scope="module")
def small_case():
    """L = 4, 3 slots, a 1.5 m hemisphere cut by the exclusion ball, and a brute-force grid over it."""
    system = _system(*SMALL)
    rng = np.random.default_rng(2024)
    uav, theta, p, g0 = _design(system, rng, 3)
    region = JammerRegion.from_system(system)
    ax = np.arange(-1.5, 1.5 + 1e-9, 0.02)
    gx, gy, gz = np.meshgrid(ax, ax, ax[ax >= 0], indexing="ij")
    grid = region.center_m + np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=-1)
    surf = [region.sample_cap(20000, rng), region.sample_base(20000, rng), region.sample_exclusion_sphere(20000, rng)]
    grid = np.concatenate([grid[region.admissible(grid)]] + surf)
    rates = np.concatenate([_rates(system, p, g0, channel_gain(system, uav, theta, part))
                            for part in np.array_split(grid, 20)], axis=1)              # (3, M)
    return system, (uav, theta, p, g0), grid, rates


def test_per_slot_agrees_with_brute_force(small_case):
    system, design, grid, rates = small_case
    tol = 1e-3
    cert = C.certify_per_slot(system, *design, tol)
    grid_worst = rates.min(axis=1)
    assert cert.converged and np.all(cert.bracket_bps_hz <= tol)
    assert np.all(cert.rate_lower_bound_bps_hz <= grid_worst + 1e-12)     # the bound holds
    assert np.all(cert.worst_rate_bps_hz <= grid_worst + tol)             # the search found the worst
    region = JammerRegion.from_system(system)
    assert np.all(region.admissible(cert.worst_jammer_m))
    uav, theta, p, g0 = design
    g_at = np.array([channel_gain(system, uav[n:n + 1], theta[n:n + 1], cert.worst_jammer_m[n:n + 1])[0, 0] for n in range(3)])
    np.testing.assert_allclose(g_at, cert.worst_gain, rtol=1e-9)
    assert np.all(cert.gain_upper_bound >= cert.worst_gain)


def test_static_agrees_with_brute_force(small_case):
    system, design, grid, rates = small_case
    tol = 1e-3
    cert = C.certify_static(system, *design, tol)
    grid_worst = rates.mean(axis=0).min()
    assert cert.converged and cert.bracket_bps_hz <= tol
    assert cert.rate_lower_bound_bps_hz <= grid_worst + 1e-12
    assert cert.worst_rate_bps_hz <= grid_worst + tol
    assert JammerRegion.from_system(system).admissible(cert.jammer_m[None])[0]
    uav, theta, p, g0 = design
    at = _rates(system, p, g0, channel_gain(system, uav, theta, cert.jammer_m[None])).mean()
    np.testing.assert_allclose(at, cert.worst_rate_bps_hz, rtol=1e-9)


def test_ordering_lower_bound_per_slot_static(small_case):
    system, design, _, _ = small_case
    cert = C.certify_worst_case(system, *design, 1e-3)
    ps, st = cert.per_slot, cert.static
    assert np.all(ps.rate_lower_bound_bps_hz <= ps.worst_rate_bps_hz)
    assert ps.mean_rate_lower_bound_bps_hz <= ps.mean_worst_rate_bps_hz <= st.worst_rate_bps_hz
    assert st.rate_lower_bound_bps_hz <= st.worst_rate_bps_hz
    assert ps.converged and st.converged


def test_results_do_not_depend_on_the_chunk_size(small_case):
    system, design, _, rates = small_case
    a = C.certify_per_slot(system, *design, 1e-3)
    b = C.certify_per_slot(system, *design, 1e-3, chunk_pairs=8)
    assert b.converged
    assert np.all(np.abs(a.worst_rate_bps_hz - b.worst_rate_bps_hz) <= 1e-3)
    assert np.all(b.rate_lower_bound_bps_hz <= rates.min(axis=1) + 1e-12)


def test_budget_exhaustion_is_reported(small_case):
    system, design, _, rates = small_case
    ps = C.certify_per_slot(system, *design, 1e-6, max_boxes_per_slot=300)
    assert not ps.converged and not np.all(ps.slot_converged)
    assert np.all(ps.rate_lower_bound_bps_hz <= rates.min(axis=1) + 1e-12)      # the bracket is still honest
    assert np.all(ps.bracket_bps_hz[~ps.slot_converged] > 1e-6)
    st = C.certify_static(system, *design, 1e-6, max_boxes=300)
    assert not st.converged and st.bracket_bps_hz > 1e-6
    assert st.rate_lower_bound_bps_hz <= rates.mean(axis=0).min() + 1e-12
    deep = C.certify_per_slot(system, *design, 1e-6, max_depth=2)
    assert not deep.converged


# ---------------------------------------------------------------------------------------------
# edge cases and input errors
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("irs", [IRS_G, IRS_M])
def test_zero_radius_is_exact(irs, rng):
    system = _deployment(irs, 3, 3, "scenario.jammer_radius_m=0")
    uav, theta, p, g0 = _design(system, rng, 5)
    cert = C.certify_worst_case(system, uav, theta, p, g0)
    g = channel_gain(system, uav, theta, system.jammer_center_m[None])[:, 0]
    np.testing.assert_allclose(cert.per_slot.worst_gain, g, rtol=1e-12)
    assert np.all(cert.per_slot.bracket_bps_hz == 0.0) and cert.static.bracket_bps_hz == 0.0
    assert np.all(cert.per_slot.worst_jammer_m == system.jammer_center_m)


def test_no_irs_is_the_closest_point(rng):
    system = _system("design.scheme=no_irs", "scenario.irs=null")
    uav, theta, p, g0 = _design(system, rng, 6)
    tol = 1e-3
    cert = C.certify_worst_case(system, uav, theta, p, g0, tol)
    region = JammerRegion.from_system(system)
    exact = system.rho / region.closest_distance_m(uav) ** 2
    np.testing.assert_allclose(cert.per_slot.worst_gain, exact, rtol=1e-9)
    assert cert.per_slot.converged and np.all(cert.per_slot.bracket_bps_hz <= tol)
    assert np.all(cert.per_slot.boxes_explored < 5000)


@pytest.mark.parametrize("kwargs, match", [
    (dict(theta=np.zeros((3, 5))), "theta"),
    (dict(uav_m=np.zeros((3, 2))), "uav_m"),
    (dict(p_w=-np.ones(3)), "p_w"),
    (dict(g0=np.ones(4)), "g0"),
    (dict(tolerance_bps_hz=0.0), "tolerance_bps_hz"),
    (dict(max_boxes_per_slot=0), "max_boxes_per_slot"),
    (dict(max_depth=0), "max_depth"),
    (dict(chunk_pairs=3), "chunk_pairs"),
    (dict(seed_points_m=np.zeros((2, 2))), "seed_points_m"),
    (dict(uav_m=np.array([[250.0, 50.0, 0.5]] * 3)), "hemisphere"),
])
def test_bad_input_names_the_argument(kwargs, match, small_case):
    system, (uav, theta, p, g0), _, _ = small_case
    args = dict(uav_m=uav, theta=theta, p_w=p, g0=g0)
    args.update({k: v for k, v in kwargs.items() if k in args})
    extra = {k: v for k, v in kwargs.items() if k not in args}
    with pytest.raises(ConfigError, match=match) as err:
        C.certify_per_slot(system, args["uav_m"], args["theta"], args["p_w"], args["g0"], **extra)
    assert isinstance(err.value, IrsLibError)
