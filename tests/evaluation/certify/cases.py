"""Instances of the certify tests: smoke systems of both deployments, random designs, admissible samples of
boxes, and the small case with a brute-force grid."""

from __future__ import annotations

import numpy as np

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.evaluation.certify.boxes import project_admissible
from irs_lib.model.exact import element_positions
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from tests.conftest import PARAMS


def smoke_system(*overrides: str):
    return resolve(load_params(PARAMS / "smoke.yaml", list(overrides)))


def deployment(irs, lx, lz, *extra):
    return smoke_system(f"scenario.irs.position_m=[{irs[0]},{irs[1]},{irs[2]}]", f"scenario.irs.lx={lx}",
                        f"scenario.irs.lz={lz}", "scenario.jammer_radius_m=20", *extra)


def random_design(system, rng, n_slots):
    """Random UAV positions at the flight height, random phases, p_avg and the true g0."""
    uav = np.column_stack([rng.uniform(0, 400, n_slots), rng.uniform(0, 200, n_slots), np.full(n_slots, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, (n_slots, system.n_elements))
    p = np.full(n_slots, system.p_avg_w)
    return uav, theta, p, signal_gain(system, uav, theta)


def rates_of(system, p, g0, gains):
    """Rates for gains of shape (N, M)."""
    return slot_rates_bps_hz(p[:, None], g0[:, None], gains, system.jammer_power_w, system.noise_w)


def samples_in_box(region, lo, hi, rng, n):
    """Admissible points of the box: uniform ones plus their projections onto the region's boundary
    (where the maxima sit), kept if they lie in the box."""
    pts = rng.uniform(lo, hi, (n, 3))
    proj, ok = project_admissible(region, pts)
    pts = np.concatenate([pts, proj[ok]])
    inside = np.all((pts >= lo - 1e-12) & (pts <= hi + 1e-12), axis=1)
    return pts[inside & region.admissible(pts)]


def random_box(region, rng, uav_m, cut_at_base=True):
    """A random box near the region: around a volume, cap or exclusion-sphere sample, or around the
    UAV's closest admissible point (where the direct term peaks), half-widths 10^-3.5 .. 10^0.5 m; cut at
    the hemisphere's base plane (as the branch and bound's boxes are) unless cut_at_base is False, when
    the box may reach below it."""
    kind = rng.integers(4)
    sphere = region.sample_exclusion_sphere(1, rng)
    if kind == 1:
        centre = region.sample_cap(1, rng)[0]
    elif kind == 2 and len(sphere):
        centre = sphere[0]
    elif kind == 3:
        centre = project_admissible(region, uav_m[None])[0][0]
    else:
        centre = region.sample_volume(2, rng)[1]
    half = 10.0 ** rng.uniform(-3.5, 0.5, 3)
    if not cut_at_base:
        return centre - half, centre + half
    lo = np.maximum(centre - half, region.center_m - np.array([region.radius_m, region.radius_m, 0.0]))
    return lo, centre + half


def element_box(system, rng):
    """A random box near one IRS element p_l: centred at p_l + t r_min e (e a uniform direction, t in
    0.5 .. 1.5, so inside or outside its exclusion ball), half-widths 10^-2.5 .. 10^0 m (some boxes hold the
    element itself)."""
    pos = element_positions(system)
    e = rng.normal(size=3)
    offset = rng.uniform(0.5, 1.5) * system.jammer_irs_min_distance_m * e / np.linalg.norm(e)
    centre = pos[rng.integers(len(pos))] + offset
    half = 10.0 ** rng.uniform(-2.5, 0.0, 3)
    return centre - half, centre + half


_COMPASS = np.concatenate([np.eye(3), -np.eye(3)])


def box_maximum(gain, region, lo, hi, rng, uav_m, n_samples=3000, starts=6, iterations=60):
    """The largest gain found at admissible points of the box [lo, hi]: dense samples (:func:`samples_in_box`,
    and the UAV's closest admissible point if it lies in the box), then a compass search from the best
    ``starts`` of them, each trial clipped to the box, projected onto the region and kept only if it stays in
    the box (the step halves on failure). gain maps (P, 3) -> (P,); None when no admissible point was found."""
    pts = samples_in_box(region, lo, hi, rng, n_samples)
    closest, ok = project_admissible(region, np.asarray(uav_m, dtype=float)[None])
    if ok[0] and np.all((closest[0] >= lo) & (closest[0] <= hi)):
        pts = np.concatenate([pts, closest])
    if len(pts) == 0:
        return None
    g = gain(pts)
    x = pts[np.argsort(-g, kind="stable")[:starts]].copy()
    fx = gain(x)
    step = np.full(len(x), 0.25 * float(np.max(hi - lo)))
    for _ in range(iterations):
        trials = np.clip(x[:, None, :] + step[:, None, None] * _COMPASS[None], lo, hi).reshape(-1, 3)
        proj, ok = project_admissible(region, trials)
        ok &= np.all((proj >= lo) & (proj <= hi), axis=1)
        ft = np.full(len(proj), -np.inf)
        if np.any(ok):
            ft[ok] = gain(proj[ok])
        ft = ft.reshape(len(x), -1)
        j = np.argmax(ft, axis=1)
        better = ft[np.arange(len(x)), j] > fx
        x[better] = proj.reshape(len(x), -1, 3)[better, j[better]]
        fx[better] = ft[better, j[better]]
        step[~better] *= 0.5
    return float(max(g.max(), fx.max()))


SMALL = ("scenario.irs.position_m=[250.8,50.0,0.5]", "scenario.irs.lx=2", "scenario.irs.lz=2",
         "scenario.jammer_radius_m=1.5", "evaluation.jammer_irs_min_distance_m=0.4")


def small_case(*extra: str):
    """L = 4, 3 slots, a 1.5 m hemisphere cut by the exclusion ball (or balls: ``extra`` overrides, e.g. the
    exact channel model with a ball about every element, or the physical cascade convention), and a
    brute-force grid over it: (system, (uav, theta, p, g0), grid (M, 3), rates (3, M)). The grid is a
    0.02 m lattice of the admissible volume plus 20,000 samples of each boundary surface."""
    system = smoke_system(*SMALL, *extra)
    rng = np.random.default_rng(2024)
    uav, theta, p, g0 = random_design(system, rng, 3)
    region = JammerRegion.from_system(system)
    ax = np.arange(-1.5, 1.5 + 1e-9, 0.02)
    gx, gy, gz = np.meshgrid(ax, ax, ax[ax >= 0], indexing="ij")
    grid = region.center_m + np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=-1)
    surf = [region.sample_cap(20000, rng), region.sample_base(20000, rng), region.sample_exclusion_sphere(20000, rng)]
    grid = np.concatenate([grid[region.admissible(grid)]] + surf)
    rates = np.concatenate([rates_of(system, p, g0, channel_gain(system, uav, theta, part))
                            for part in np.array_split(grid, 20)], axis=1)              # (3, M)
    return system, (uav, theta, p, g0), grid, rates


# the small case under each channel model and cascade convention: (channel model, convention) -> overrides
MODEL_CASES = {
    ("far_field", "paper"): (),
    ("far_field", "physical"): ("scenario.cascade_convention=physical",),
    ("exact", "paper"): ("scenario.channel_model=exact",),
    ("exact", "physical"): ("scenario.channel_model=exact", "scenario.cascade_convention=physical"),
}
_BUILT = {}


def model_case(key):
    """:func:`small_case` of one (channel model, convention) of MODEL_CASES, built once per process."""
    if key not in _BUILT:
        _BUILT[key] = small_case(*MODEL_CASES[key])
    return _BUILT[key]


def region_excess_m(region, x_m):
    """How far each position (P, 3) lies outside the region, metres (<= 0 inside): the largest of
    |x - c| - D_m, c_z - x_z and rho_0 - |x - r|, in the arithmetic of JammerRegion.admissible."""
    rel = np.asarray(x_m, dtype=float) - region.center_m
    excess = np.maximum(np.sqrt(np.einsum("pk,pk->p", rel, rel)) - region.radius_m, -rel[:, 2])
    if region.excludes:
        d = np.sqrt(np.einsum("pk,pk->p", x_m - region.irs_m, x_m - region.irs_m))
        excess = np.maximum(excess, region.min_irs_distance_m - d)
    return excess
