"""A certified worst case over the admissible jammer region, by branch and bound.

For fixed (q, p, theta) the per-slot worst case min_x r_n(x) and the static worst case
min_x (1/N) sum_n r_n(x) are minimised over the admissible region (the hemisphere minus the open
exclusion ball around the IRS, :class:`irs_lib.model.jammer.JammerRegion`) to within a stated tolerance,
with a certificate: every box of a partition of the region is either bounded below the incumbent's
threshold or split. The bounds are derived in ``docs/certified_worst_case.md``; in short, over a box

    g_n(x) <= a_max^2 + b_max^2 F_max^2 + 2 (a b)_ext X,

with a = sqrt(rho)/d_mu, b = sqrt(rho)/d_mr at the box's extreme admissible distances, F_max a bound
on the centred array factor |AF_c| (value and gradient at the box centre plus a curvature term), and
X a bound on Re(e^{j kappa s(x)} AF_c(u(x))) from the range of the path-length phase s over the box.
The bound tends to the exact gain as the box shrinks.

Everything is vectorised over (slot, box) pairs and evaluated in chunks of bounded size, so the
memory is O(chunk * L) whatever N and the number of boxes (the box stack itself holds a few numbers
per box).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.channels import element_indices, irs_channel
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.model.system import System

CHUNK_ELEMENTS = 2**21           # complex entries of one chunk's gathered IRS weights (32 MiB)
INITIAL_BOXES_PER_RADIUS = 4     # the first partition: cubes of side D_m / 4
DEFAULT_SEED_SAMPLES = 256       # default seed positions per sampler (volume, cap, base, exclusion sphere)
ROUNDING_ALLOWANCE = 1e-11       # relative slack added to every bound for floating-point rounding (phases ~1e3 rad)
PRUNE_SAFETY = 1e-9              # prune at (1 - PRUNE_SAFETY) * tolerance so rounding never breaks the bracket
_SQRT3 = np.sqrt(3.0)


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PerSlotCertificate:
    """Per-slot worst case with its certificate; arrays have shape (N,), positions (N, 3) metres.

    worst_gain / worst_jammer_m: the largest jamming gain found at an admissible position (linear).
    gain_upper_bound: certified sup of g_n over the admissible region (linear).
    worst_rate_bps_hz = r_n(worst_gain) >= the true per-slot worst rate >= rate_lower_bound_bps_hz
    = r_n(gain_upper_bound). slot_converged[n]: the bracket of slot n is <= tolerance_bps_hz.
    boxes_explored: boxes bounded for the slot; iterations: rounds of the vectorised loop in which
    the slot had boxes split.
    """

    worst_gain: np.ndarray
    worst_jammer_m: np.ndarray
    gain_upper_bound: np.ndarray
    worst_rate_bps_hz: np.ndarray
    rate_lower_bound_bps_hz: np.ndarray
    boxes_explored: np.ndarray
    iterations: np.ndarray
    slot_converged: np.ndarray
    tolerance_bps_hz: float

    @property
    def converged(self) -> bool:
        """True when every slot's bracket is within the tolerance."""
        return bool(np.all(self.slot_converged))

    @property
    def bracket_bps_hz(self) -> np.ndarray:
        """worst_rate - rate_lower_bound per slot, (N,), >= 0."""
        return self.worst_rate_bps_hz - self.rate_lower_bound_bps_hz

    @property
    def mean_worst_rate_bps_hz(self) -> float:
        """(1/N) sum_n of the found per-slot worst rates."""
        return float(np.mean(self.worst_rate_bps_hz))

    @property
    def mean_rate_lower_bound_bps_hz(self) -> float:
        """(1/N) sum_n of the certified per-slot lower bounds."""
        return float(np.mean(self.rate_lower_bound_bps_hz))


@dataclass(frozen=True)
class StaticCertificate:
    """One jammer position for the whole flight minimising the average rate, with its certificate.

    jammer_m (3,) metres: the admissible position found; worst_rate_bps_hz: the average rate there;
    rate_lower_bound_bps_hz: certified lower bound on min_x (1/N) sum_n r_n(x); converged: the
    bracket is <= tolerance_bps_hz. boxes_explored: boxes bounded (each for all N slots);
    iterations: rounds of the vectorised loop.
    """

    jammer_m: np.ndarray
    worst_rate_bps_hz: float
    rate_lower_bound_bps_hz: float
    boxes_explored: int
    iterations: int
    converged: bool
    tolerance_bps_hz: float

    @property
    def bracket_bps_hz(self) -> float:
        return self.worst_rate_bps_hz - self.rate_lower_bound_bps_hz


@dataclass(frozen=True)
class WorstCaseCertificate:
    """Both certificates of one design; by construction lower bound <= per-slot worst <= static worst."""

    per_slot: PerSlotCertificate
    static: StaticCertificate


# ---------------------------------------------------------------------------------------------
# the model, precomputed once per call
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Model:
    """What the gains and bounds read. Per-slot arrays have a leading N axis.

    weights (N, L): c_l = h_ru,l[n] e^{j theta_l[n]} (l = ix * Lz + iz); the reflected jamming amplitude is
    sqrt(rho)/d_mr e^{j kappa (d_mr + v.u)} AF_c(u_x, u_z) with the centred array factor
    AF_c(phi) = sum_l c_l e^{j k (ixc_l phi_x + izc_l phi_z)}, ixc = ix - (Lx-1)/2, izc = iz - (Lz-1)/2,
    k = kappa * spacing, v = spacing * ((Lx-1)/2, 0, (Lz-1)/2) (the array centre from the reference element).
    """

    region: JammerRegion
    sqrt_rho: float
    wavenumber_rad_per_m: float          # kappa = 2 pi / lambda
    element_wavenumber_rad: float        # k = kappa * spacing
    uav_m: np.ndarray                    # (N, 3)
    uav_hemisphere_near_m: np.ndarray    # (N,) closest distance UAV -> hemisphere
    uav_hemisphere_far_m: np.ndarray     # (N,) farthest distance UAV -> hemisphere
    irs_m: np.ndarray | None
    exclusion_m: float                   # 0 without an exclusion ball
    irs_hemisphere_near_m: float
    irs_hemisphere_far_m: float
    centre_offset_m: np.ndarray          # v, (3,)
    weights: np.ndarray                  # (N, L) complex
    ixc: np.ndarray                      # (Lx,)
    izc: np.ndarray                      # (Lz,)
    weight_abs_sum: np.ndarray           # (N,) sum_l |c_l|: sup |AF_c|
    af_curvature: np.ndarray             # (N,) k^2 lambda_max(sum_l |c_l| i_l i_l^T): sup |d^2 AF_c| per unit |dphi|^2
    af_gradient_bound: np.ndarray        # (N,) k |(sum_l |c_l| |ixc_l|, sum_l |c_l| |izc_l|)|: sup |grad AF_c|

    @property
    def has_irs(self) -> bool:
        return self.irs_m is not None and self.weights.shape[1] > 0

    @property
    def n_elements(self) -> int:
        return int(self.weights.shape[1])


def _build_model(system: "System", uav: np.ndarray, theta: np.ndarray) -> _Model:
    region = JammerRegion.from_system(system)
    kappa = 2.0 * np.pi / float(system.wavelength_m)
    n = len(uav)
    has_irs = system.irs_m is not None and system.n_elements > 0
    lx, lz = (int(system.irs_lx), int(system.irs_lz)) if has_irs else (0, 0)
    spacing = float(system.element_spacing_m) if has_irs else 0.0
    if has_irs:
        irs = np.asarray(system.irs_m, dtype=float)
        weights = np.exp(1j * theta) * irs_channel(uav, system)
        ix, iz = element_indices(lx, lz)
        ixc_l, izc_l = ix - (lx - 1) / 2.0, iz - (lz - 1) / 2.0
        mag = np.abs(weights)
        mxx, mzz, mxz = mag @ ixc_l**2, mag @ izc_l**2, mag @ (ixc_l * izc_l)
        lam_max = 0.5 * (mxx + mzz) + np.sqrt(0.25 * (mxx - mzz) ** 2 + mxz**2)
        k_el = kappa * spacing
        grad_bound = k_el * np.hypot(mag @ np.abs(ixc_l), mag @ np.abs(izc_l))
        near_r = float(region.closest_distance_m(irs))
        far_r = float(region.farthest_distance_m(irs))
        exclusion = region.min_irs_distance_m if region.excludes else 0.0
    else:
        irs, weights, mag = None, np.zeros((n, 0), dtype=complex), np.zeros((n, 0))
        lam_max, grad_bound, k_el, near_r, far_r, exclusion = np.zeros(n), np.zeros(n), 0.0, np.inf, np.inf, 0.0
    return _Model(
        region=region,
        sqrt_rho=float(np.sqrt(system.rho)),
        wavenumber_rad_per_m=kappa,
        element_wavenumber_rad=k_el,
        uav_m=uav,
        uav_hemisphere_near_m=region.closest_distance_m(uav),
        uav_hemisphere_far_m=region.farthest_distance_m(uav),
        irs_m=irs,
        exclusion_m=float(exclusion),
        irs_hemisphere_near_m=near_r,
        irs_hemisphere_far_m=far_r,
        centre_offset_m=np.array([spacing * (lx - 1) / 2.0, 0.0, spacing * (lz - 1) / 2.0]) if has_irs else np.zeros(3),
        weights=weights,
        ixc=np.arange(lx) - (lx - 1) / 2.0,
        izc=np.arange(lz) - (lz - 1) / 2.0,
        weight_abs_sum=mag.sum(axis=1),
        af_curvature=k_el**2 * lam_max,
        af_gradient_bound=grad_bound,
    )


# ---------------------------------------------------------------------------------------------
# the amplitude at points (value, and the array factor's gradient for the bounds)
# ---------------------------------------------------------------------------------------------
@dataclass
class _PointTerms:
    """Terms of h_n(x) = D + F at P (slot, point) pairs; every array has a leading P axis."""

    d_mu_m: np.ndarray          # (P,) UAV distance
    u_mu: np.ndarray            # (P, 3) unit vector UAV -> x
    d_mr_m: np.ndarray          # (P,) IRS distance (inf without IRS)
    u_mr: np.ndarray            # (P, 3) unit vector IRS -> x
    af: np.ndarray              # (P,) AF_c(u_x, u_z)
    af_grad: np.ndarray | None  # (P, 2) d AF_c / d(phi_x, phi_z)
    phase_rad: np.ndarray       # (P,) kappa (d_mu + d_mr + v.u_mr) + arg AF_c: the relative phase of F and D

    def gain(self, model: _Model) -> np.ndarray:
        """|D + F|^2 = a^2 + b^2 |AF_c|^2 + 2 a b |AF_c| cos(phase), (P,)."""
        a = model.sqrt_rho / self.d_mu_m
        if not model.has_irs:
            return a * a
        b_af = model.sqrt_rho / self.d_mr_m * np.abs(self.af)
        return a * a + b_af * b_af + 2.0 * a * b_af * np.cos(self.phase_rad)


def _unit_and_distance(points_m: np.ndarray, origin_m: np.ndarray):
    rel = points_m - origin_m
    d = np.sqrt(np.einsum("pk,pk->p", rel, rel))
    return rel / np.maximum(d, 1e-300)[:, None], d


def _array_factor(model: _Model, slot: np.ndarray, u_mr: np.ndarray, gradient: bool, slots_tiled: bool):
    """AF_c at the direction cosines of u_mr (P, 3) for slot[p], and its gradient (P, 2) if asked.

    slots_tiled: the pairs are box-major blocks holding every slot once (slot = tile(arange(N), B)) with
    one direction per block; then the weights multiply as one (N Lx, Lz) @ (Lz, B) product instead of
    being gathered per pair.
    """
    k, ixc, izc = model.element_wavenumber_rad, model.ixc, model.izc
    lx, lz = len(ixc), len(izc)
    n = len(model.weights)
    rows = u_mr[::n] if slots_tiled else u_mr
    ex = np.exp(1j * k * rows[:, 0:1] * ixc)                                 # (R, Lx)
    ez = np.exp(1j * k * rows[:, 2:3] * izc)                                 # (R, Lz)
    ez_all = np.stack([ez, ez * izc], axis=-1) if gradient else ez[..., None]  # (R, Lz, c)
    if slots_tiled:
        b, c = len(rows), ez_all.shape[-1]
        t = (model.weights.reshape(n * lx, lz) @ ez_all.transpose(1, 0, 2).reshape(lz, b * c))
        t = t.reshape(n, lx, b, c)                                            # (N, Lx, B, c)
        af = np.einsum("nibc,bi->bnc", t, ex).reshape(b * n, c)
        grad_x = np.einsum("nib,bi->bn", t[..., 0], ex * ixc).ravel() if gradient else None
    else:
        w = np.take(model.weights, slot, axis=0).reshape(-1, lx, lz)         # (P, Lx, Lz); faster than weights[slot]
        t = np.matmul(w, ez_all)                                              # (P, Lx, c)
        af = np.einsum("pic,pi->pc", t, ex)
        grad_x = np.einsum("pi,pi->p", t[..., 0], ex * ixc) if gradient else None
    if not gradient:
        return af[:, 0], None
    return af[:, 0], 1j * k * np.stack([grad_x, af[:, 1]], axis=-1)


def _point_terms(model: _Model, slot: np.ndarray, x_m: np.ndarray, gradient: bool, slots_tiled: bool = False) -> _PointTerms:
    """Terms of the jamming amplitude for slot[p] at x_m[p]; slot (P,) int, x_m (P, 3).
    slots_tiled: see :func:`_array_factor` (x_m constant within each block of N pairs)."""
    u_mu, d_mu = _unit_and_distance(x_m, model.uav_m[slot])
    p = len(slot)
    if not model.has_irs:
        zeros = np.zeros(p)
        return _PointTerms(d_mu, u_mu, np.full(p, np.inf), np.zeros((p, 3)), zeros.astype(complex),
                           np.zeros((p, 2), dtype=complex) if gradient else None, zeros)
    u_mr, d_mr = _unit_and_distance(x_m, model.irs_m)
    af, af_grad = _array_factor(model, slot, u_mr, gradient, slots_tiled)
    path = d_mu + d_mr + u_mr @ model.centre_offset_m
    phase = model.wavenumber_rad_per_m * path + np.angle(af)
    return _PointTerms(d_mu, u_mu, d_mr, u_mr, af, af_grad, phase)


# ---------------------------------------------------------------------------------------------
# box geometry
# ---------------------------------------------------------------------------------------------
def _box_nearest_m(p_m, lo_m, hi_m) -> np.ndarray:
    """Distance from p to the closest point of each box [lo, hi]; (P, 3) arrays (or p (3,)) -> (P,)."""
    gap = np.maximum(np.maximum(lo_m - p_m, p_m - hi_m), 0.0)
    return np.sqrt(np.einsum("pk,pk->p", gap, gap))


def _box_farthest_m(p_m, lo_m, hi_m) -> np.ndarray:
    """Distance from p to the farthest corner of each box; -> (P,)."""
    far = np.maximum(np.abs(p_m - lo_m), np.abs(p_m - hi_m))
    return np.sqrt(np.einsum("pk,pk->p", far, far))


def _meets_region(model: _Model, lo_m: np.ndarray, hi_m: np.ndarray) -> np.ndarray:
    """False only for boxes that certainly miss the admissible region (boxes lie in z >= c_z)."""
    region = model.region
    ok = _box_nearest_m(region.center_m, lo_m, hi_m) <= region.radius_m
    if model.exclusion_m > 0.0:
        ok &= _box_farthest_m(model.irs_m, lo_m, hi_m) >= model.exclusion_m
    return ok


def _project_admissible(region: JammerRegion, x_m: np.ndarray):
    """A nearby admissible point for each x (P, 3): the hemisphere projection, pushed out of the
    exclusion ball radially. Returns (points (P, 3), ok (P,)); ok is False where the result is not admissible."""
    y = region.project_to_hemisphere(x_m)
    if region.excludes:
        u, d = _unit_and_distance(y, region.irs_m)
        inside = d < region.min_irs_distance_m
        y = np.where(inside[:, None], region.irs_m + region.min_irs_distance_m * u, y)
    return y, region.admissible(y)


def _initial_boxes(region: JammerRegion):
    """A grid of cubes of side D_m / 4 over the hemisphere's bounding box: (lo (B, 3), hi (B, 3))."""
    m = INITIAL_BOXES_PER_RADIUS
    side = region.radius_m / m
    ix, iy, iz = np.meshgrid(np.arange(2 * m), np.arange(2 * m), np.arange(m), indexing="ij")
    idx = np.stack([ix.ravel(), iy.ravel(), iz.ravel()], axis=-1).astype(float)
    lo = region.center_m + np.array([-region.radius_m, -region.radius_m, 0.0]) + side * idx
    return lo, lo + side


def _split_octants(lo_m: np.ndarray, hi_m: np.ndarray):
    """The 8 children of each box, child-major within each parent: (8P, 3) twice, parent index (8P,)."""
    mid = 0.5 * (lo_m + hi_m)
    bits = ((np.arange(8)[:, None] >> np.arange(3)) & 1).astype(bool)          # (8, 3)
    lo_c = np.where(bits[None], mid[:, None, :], lo_m[:, None, :]).reshape(-1, 3)
    hi_c = np.where(bits[None], hi_m[:, None, :], mid[:, None, :]).reshape(-1, 3)
    return lo_c, hi_c, np.repeat(np.arange(len(lo_m)), 8)


# ---------------------------------------------------------------------------------------------
# the bound
# ---------------------------------------------------------------------------------------------
def _max_cos(lo_rad: np.ndarray, hi_rad: np.ndarray) -> np.ndarray:
    """max of cos(t) over t in [lo, hi], elementwise (1 where the interval holds a multiple of 2 pi)."""
    two_pi = 2.0 * np.pi
    m = np.ceil(lo_rad / two_pi)
    contains = m * two_pi <= hi_rad
    gap = np.minimum(lo_rad - (m - 1.0) * two_pi, m * two_pi - hi_rad)
    return np.where(contains, 1.0, np.cos(np.clip(gap, 0.0, np.pi)))


@dataclass(frozen=True)
class _Jet:
    """Bounds over a box on a function f and its directional derivatives along any unit direction:
    value >= |f|, d1 >= |d f/dt|, d2 >= |d^2 f/dt^2| (arrays (P,)). Sums and products follow the
    triangle inequality and the product rule, so the bounds compose."""

    value: np.ndarray
    d1: np.ndarray
    d2: np.ndarray

    def __add__(self, other: "_Jet") -> "_Jet":
        return _Jet(self.value + other.value, self.d1 + other.d1, self.d2 + other.d2)

    def __mul__(self, other: "_Jet") -> "_Jet":
        return _Jet(self.value * other.value, self.d1 * other.value + self.value * other.d1,
                    self.d2 * other.value + 2.0 * self.d1 * other.d1 + self.value * other.d2)


def _inverse_distance_jet(sqrt_rho: float, nearest_m: np.ndarray) -> _Jet:
    """sqrt(rho) / |x - p| over a box at distance nearest_m from p: |f'| <= c/d^2, |f''| <= 2c/d^3."""
    with np.errstate(divide="ignore"):
        return _Jet(sqrt_rho / nearest_m, sqrt_rho / nearest_m**2, 2.0 * sqrt_rho / nearest_m**3)


def _unit_deviation(radius_m, near_m, centre_m) -> np.ndarray:
    """Bound on |u(x) - u(x0)| for |x - x0| <= radius, |x - p| >= near, |x0 - p| = centre (u = unit vector from p)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        dev = radius_m / np.sqrt(near_m * centre_m)
    return np.where(np.isfinite(dev), np.minimum(dev, 2.0), 2.0)


@dataclass
class _BoxBounds:
    """Per (slot, box) pair, (P,) arrays unless noted.

    ub = min(ub_envelope, ub_taylor) plus the rounding allowance: certified upper bound on g over the
    box's admissible points (ub_taylor holds over the whole box, inf where the box touches the UAV or
    the IRS); g_centre, grad_g (P, 3) and hess_g: g at the centre, its gradient there and a bound on
    |d^2 g / dt^2| over the whole box; g_point at point_m (P, 3): the gain at an admissible point of
    the box (-inf where none was found)."""

    ub: np.ndarray
    ub_envelope: np.ndarray
    ub_taylor: np.ndarray
    g_centre: np.ndarray
    grad_g: np.ndarray
    hess_g: np.ndarray
    g_point: np.ndarray
    point_m: np.ndarray


def _box_bounds(model: _Model, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray, slots_tiled: bool = False) -> _BoxBounds:
    """Certified bounds on g_slot(x) over each box [lo, hi] (slot (P,) int, lo_m/hi_m (P, 3)), and an incumbent.

    ub = min(envelope bound, second-order Taylor bound); both are derived in docs/certified_worst_case.md.
    """
    x0 = 0.5 * (lo_m + hi_m)
    half = 0.5 * (hi_m - lo_m)
    radius = np.sqrt(np.einsum("pk,pk->p", half, half))
    r2 = radius * radius
    t = _point_terms(model, slot, x0, gradient=True, slots_tiled=slots_tiled)
    q = model.uav_m[slot]
    sr, kappa = model.sqrt_rho, model.wavenumber_rad_per_m

    d_mu_box = _box_nearest_m(q, lo_m, hi_m)
    a_max = sr / np.maximum(np.maximum(d_mu_box, model.uav_hemisphere_near_m[slot]), 1e-300)
    a_min = sr / np.minimum(_box_farthest_m(q, lo_m, hi_m), model.uav_hemisphere_far_m[slot])
    a0 = sr / t.d_mu_m
    grad_a = -sr * t.u_mu / t.d_mu_m[:, None] ** 2
    jet_a = _inverse_distance_jet(sr, d_mu_box)
    if not model.has_irs:
        ub_env = a_max * a_max
        g_centre = a0 * a0
        grad_g = 2.0 * a0[:, None] * grad_a
        jet_g = jet_a * jet_a
        scale = a_max * a_max
    else:
        r = model.irs_m
        d_mr_box = _box_nearest_m(r, lo_m, hi_m)
        d_mr_lo = np.maximum(np.maximum(d_mr_box, model.exclusion_m), model.irs_hemisphere_near_m)
        b_max = sr / np.maximum(d_mr_lo, 1e-300)
        b_min = sr / np.minimum(_box_farthest_m(r, lo_m, hi_m), model.irs_hemisphere_far_m)
        h_curv = model.af_curvature[slot]
        af_abs = np.abs(t.af)
        grad_af_norm = np.sqrt(np.sum(np.abs(t.af_grad) ** 2, axis=-1))

        # envelope bound: the array factor over the admissible points (value, gradient, curvature at u0)
        du = _unit_deviation(radius, d_mr_lo, t.d_mr_m)
        af_dev = grad_af_norm * du + 0.5 * h_curv * du * du
        af_max = np.minimum(af_abs + af_dev, model.weight_abs_sum[slot])
        # ... and the path length s = d_mu + d_mr + v.u_mr: linear part at x0 plus remainders
        v = model.centre_offset_m
        v_norm = float(np.sqrt(v @ v))
        grad_s = t.u_mu + t.u_mr + (v[None, :] - (t.u_mr @ v)[:, None] * t.u_mr) / t.d_mr_m[:, None]
        lin = np.einsum("pk,pk->p", np.abs(grad_s), half)
        with np.errstate(divide="ignore", invalid="ignore"):
            rem_v = v_norm * r2 / (_SQRT3 * d_mr_box**2)
            dev_hi = lin + 0.5 * r2 / d_mu_box + 0.5 * r2 / d_mr_box + rem_v
            dev_lo = -lin - rem_v
        smooth = (d_mr_box > 0.0) & (d_mu_box > 0.0)
        dev_hi, dev_lo = np.where(smooth, dev_hi, 0.0), np.where(smooth, dev_lo, 0.0)
        cos_max = np.where(smooth, _max_cos(t.phase_rad + kappa * dev_lo, t.phase_rad + kappa * dev_hi), 1.0)
        cross = np.minimum(af_abs * cos_max + af_dev, af_max)
        ab = np.where(cross >= 0.0, a_max * b_max, a_min * b_min)
        ub_env = a_max * a_max + (b_max * af_max) ** 2 + 2.0 * ab * cross
        scale = (a_max + b_max * af_max) ** 2

        # exact gradient at x0 of g = |a + b E A|, E = e^{j kappa s}, A = AF_c(u(x))
        b0 = sr / t.d_mr_m
        e0 = np.exp(1j * kappa * (t.d_mu_m + t.d_mr_m + t.u_mr @ v))             # E at x0
        e_a = e0 * t.af
        grad_b = -sr * t.u_mr / t.d_mr_m[:, None] ** 2
        proj_x = (np.array([1.0, 0.0, 0.0]) - t.u_mr[:, 0:1] * t.u_mr) / t.d_mr_m[:, None]
        proj_z = (np.array([0.0, 0.0, 1.0]) - t.u_mr[:, 2:3] * t.u_mr) / t.d_mr_m[:, None]
        grad_af = t.af_grad[:, 0:1] * proj_x + t.af_grad[:, 1:2] * proj_z             # (P, 3) complex
        h0 = a0 + b0 * e_a
        grad_h = grad_a + e_a[:, None] * grad_b + (b0 * e0)[:, None] * (1j * kappa * t.af[:, None] * grad_s + grad_af)
        g_centre = np.abs(h0) ** 2
        grad_g = 2.0 * np.real(np.conj(h0)[:, None] * grad_h)

        # jets over the whole box (the Taylor segment x0 -> x may leave the admissible region)
        dub_mu = _unit_deviation(radius, d_mu_box, t.d_mu_m)
        dub_mr = _unit_deviation(radius, d_mr_box, t.d_mr_m)
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = np.minimum(2.0, np.linalg.norm(t.u_mu + t.u_mr, axis=-1) + dub_mu + dub_mr) + v_norm / d_mr_box
            s2 = 1.0 / d_mu_box + 1.0 / d_mr_box + v_norm * (2.0 / _SQRT3) / d_mr_box**2
            g1 = np.minimum(grad_af_norm + h_curv * dub_mr, model.af_gradient_bound[slot])
            af_box = np.minimum(af_abs + grad_af_norm * dub_mr + 0.5 * h_curv * dub_mr**2, model.weight_abs_sum[slot])
            jet_af = _Jet(af_box, g1 / d_mr_box, (h_curv + (2.0 / _SQRT3) * g1) / d_mr_box**2)
        jet_e = _Jet(np.ones_like(s1), kappa * s1, kappa**2 * s1**2 + kappa * s2)
        jet_b = _inverse_distance_jet(sr, d_mr_box)
        jet_reflected = jet_b * jet_af
        jet_cross = jet_a * jet_b * jet_e * jet_af
        jet_g = jet_a * jet_a + jet_reflected * jet_reflected + jet_cross + jet_cross

    with np.errstate(invalid="ignore"):
        hess_g = np.where(np.isfinite(jet_g.d2), jet_g.d2, np.inf)
        ub_taylor = g_centre + np.einsum("pk,pk->p", np.abs(grad_g), half) + 0.5 * hess_g * r2
    ub_taylor = np.where(np.isfinite(ub_taylor), ub_taylor, np.inf)
    ub = np.minimum(ub_env, ub_taylor) + ROUNDING_ALLOWANCE * scale

    # incumbent: the centre where admissible, else a projection (evaluated separately)
    g_point = t.gain(model)
    point = x0.copy()
    centre_ok = model.region.admissible(x0)
    g_point[~centre_ok] = -np.inf
    need = np.nonzero(~centre_ok)[0]
    if len(need):
        y, ok = _project_admissible(model.region, x0[need])
        sel = need[ok]
        if len(sel):
            g_point[sel] = _point_terms(model, slot[sel], y[ok], gradient=False).gain(model)
            point[sel] = y[ok]
    return _BoxBounds(ub, ub_env, ub_taylor, g_centre, grad_g, hess_g, g_point, point)


# ---------------------------------------------------------------------------------------------
# rates
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Rates:
    """The slot rates as a function of the jamming gain; arrays (N,)."""

    signal_w: np.ndarray          # p[n] g0[n]
    jammer_power_w: float
    noise_w: float

    def rate(self, slot, gain) -> np.ndarray:
        return slot_rates_bps_hz(self.signal_w[slot], 1.0, gain, self.jammer_power_w, self.noise_w)

    def derivatives(self, slot, gain):
        """(dr/dg, d^2r/dg^2) at the given gains; |dr/dg| and d^2r/dg^2 decrease in g >= 0."""
        s, pm = self.signal_w[slot], self.jammer_power_w
        y = pm * np.asarray(gain) + self.noise_w
        ln2 = np.log(2.0)
        return pm / ln2 * (1.0 / (y + s) - 1.0 / y), pm**2 / ln2 * (1.0 / y**2 - 1.0 / (y + s) ** 2)

    def gain_at_rate(self, slot, rate_bps_hz) -> np.ndarray:
        """The jamming gain at which slot's rate equals rate_bps_hz (inf where the rate is <= 0 or no jammer)."""
        rate_bps_hz = np.asarray(rate_bps_hz, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (self.signal_w[slot] / np.expm1(rate_bps_hz * np.log(2.0)) - self.noise_w) / self.jammer_power_w
        return np.where((rate_bps_hz > 0.0) & (self.jammer_power_w > 0.0), g, np.inf)


# ---------------------------------------------------------------------------------------------
# a stack of boxes (depth-first order keeps it small)
# ---------------------------------------------------------------------------------------------
class _BoxStack:
    """Boxes waiting to be split: columns lo (3), hi (3), key (slot or -1), score, depth."""

    def __init__(self):
        self._cols = None
        self.size = 0

    def push(self, lo, hi, key, score, depth):
        new = [lo, hi, key, score, depth]
        n = len(key)
        if n == 0:
            return
        if self._cols is None:
            self._cols = [np.empty((max(4 * n, 1024),) + c.shape[1:], dtype=c.dtype) for c in new]
        if self.size + n > len(self._cols[0]):
            cap = max(2 * len(self._cols[0]), self.size + n)
            grown = [np.empty((cap,) + c.shape[1:], dtype=c.dtype) for c in self._cols]
            for g, c in zip(grown, self._cols):
                g[: self.size] = c[: self.size]
            self._cols = grown
        for c, v in zip(self._cols, new):
            c[self.size: self.size + n] = v
        self.size += n

    def pop(self, n):
        n = min(n, self.size)
        out = [c[self.size - n: self.size].copy() for c in self._cols]
        self.size -= n
        return out


def _within_budget(used: np.ndarray, key: np.ndarray, live: np.ndarray, budget: int) -> np.ndarray:
    """Mask of the live parents that may still be split: counting 8 children per split, in order,
    per key (slot), the key's boxes stay <= budget. used (K,) boxes so far; key, live (P,)."""
    idx = np.nonzero(live)[0]
    order = np.argsort(key[idx], kind="stable")
    sorted_key = key[idx][order]
    rank = np.empty(len(idx), dtype=np.int64)
    rank[order] = np.arange(len(idx)) - np.searchsorted(sorted_key, sorted_key, side="left")
    ok = np.zeros(len(key), dtype=bool)
    ok[idx] = used[key[idx]] + 8 * (rank + 1) <= budget
    return ok


# ---------------------------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------------------------
def _check_inputs(system, uav_m, theta, p_w, g0, tolerance_bps_hz, budget_name, budget, max_depth, chunk_pairs):
    uav = np.asarray(uav_m, dtype=float)
    if uav.ndim != 2 or uav.shape[1] != 3 or len(uav) == 0 or not np.all(np.isfinite(uav)):
        raise ConfigError(f"uav_m: expected a finite (N, 3) array with N >= 1, got shape {uav.shape}")
    n = len(uav)
    n_el = int(system.n_elements)
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (n, n_el) or not np.all(np.isfinite(theta)):
        raise ConfigError(f"theta: expected a finite ({n}, {n_el}) array (N slots, L elements), got shape {theta.shape}")
    arrays = []
    for name, arr in (("p_w", p_w), ("g0", g0)):
        a = np.asarray(arr, dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a < 0.0):
            raise ConfigError(f"{name}: expected a finite, non-negative ({n},) array, got shape {a.shape}")
        arrays.append(a)
    if not (np.isfinite(tolerance_bps_hz) and tolerance_bps_hz > 0.0):
        raise ConfigError(f"tolerance_bps_hz: must be finite and > 0, got {tolerance_bps_hz}")
    for name, value, low in ((budget_name, budget, 1), ("max_depth", max_depth, 1)):
        if int(value) != value or value < low:
            raise ConfigError(f"{name}: must be an integer >= {low}, got {value}")
    if chunk_pairs is not None and (int(chunk_pairs) != chunk_pairs or chunk_pairs < 8):
        raise ConfigError(f"chunk_pairs: must be an integer >= 8 or None, got {chunk_pairs}")
    region = JammerRegion.from_system(system)
    if np.any(region.closest_distance_m(uav) <= 0.0):
        raise ConfigError("uav_m: a UAV position lies in the jammer's hemisphere (the jamming gain is unbounded there)")
    return uav, theta, arrays[0], arrays[1]


def _chunk_pairs(model: _Model, chunk_pairs: int | None) -> int:
    if chunk_pairs is not None:
        return int(chunk_pairs)
    return int(max(64, CHUNK_ELEMENTS // max(model.n_elements, 1)))


def _default_seeds(region: JammerRegion) -> np.ndarray:
    """Deterministic seed positions: volume, cap, base and exclusion-sphere samples, (K, 3)."""
    rng = np.random.default_rng(20240611)
    k = DEFAULT_SEED_SAMPLES
    return np.concatenate([region.sample_volume(k, rng, include_center=True), region.sample_cap(k, rng),
                           region.sample_base(k, rng), region.sample_exclusion_sphere(k, rng)])


def _seed_array(model: _Model, seed_points_m, n: int) -> np.ndarray:
    """Admissible seeds per slot, (N, K, 3): the given or default ones, plus each slot's closest point."""
    region = model.region
    if seed_points_m is None:
        default = _default_seeds(region)
        seeds = np.broadcast_to(default, (n,) + default.shape)
    else:
        seeds = np.asarray(seed_points_m, dtype=float)
        if seeds.ndim == 2 and seeds.shape[1] == 3:
            seeds = np.broadcast_to(seeds, (n,) + seeds.shape)
        elif not (seeds.ndim == 3 and seeds.shape[0] == n and seeds.shape[2] == 3):
            raise ConfigError(f"seed_points_m: expected (K, 3) or ({n}, K, 3) positions, got shape {seeds.shape}")
    closest, _ = _project_admissible(model.region, model.uav_m)
    return np.concatenate([seeds, closest[:, None, :]], axis=1)


def _evaluate_chunked(model: _Model, slot: np.ndarray, x_m: np.ndarray, chunk: int) -> np.ndarray:
    """g_slot[p](x_m[p]) for P pairs, chunk pairs at a time; -inf where x is not admissible."""
    g = np.full(len(slot), -np.inf)
    ok = model.region.admissible(x_m)
    idx = np.nonzero(ok)[0]
    for s in range(0, len(idx), chunk):
        sel = idx[s: s + chunk]
        g[sel] = _point_terms(model, slot[sel], x_m[sel], gradient=False).gain(model)
    return g


# ---------------------------------------------------------------------------------------------
# per-slot branch and bound
# ---------------------------------------------------------------------------------------------
class _SlotIncumbents:
    """Best admissible (gain, position) per slot and the pruning threshold derived from it."""

    def __init__(self, n: int, rates: _Rates, tolerance_bps_hz: float):
        self.gain = np.full(n, -np.inf)
        self.point_m = np.full((n, 3), np.nan)
        self._rates = rates
        self._tol = tolerance_bps_hz * (1.0 - PRUNE_SAFETY)
        self._all = np.arange(n)
        self.threshold = np.full(n, -np.inf)

    def offer(self, slot: np.ndarray, gain: np.ndarray, point_m: np.ndarray):
        valid = np.isfinite(gain)
        slot, gain, point_m = slot[valid], gain[valid], point_m[valid]
        if len(slot) == 0:
            return
        before = self.gain.copy()
        np.maximum.at(self.gain, slot, gain)
        hits = np.nonzero((gain >= self.gain[slot]) & (gain > before[slot]))[0]
        if len(hits):
            _, first = np.unique(slot[hits], return_index=True)
            self.point_m[slot[hits[first]]] = point_m[hits[first]]
        have = np.isfinite(self.gain)
        thr = self._rates.gain_at_rate(self._all, self._rates.rate(self._all, np.where(have, self.gain, 0.0)) - self._tol)
        self.threshold = np.where(have, thr, -np.inf)


def _prepare(system, uav_m, theta, p_w, g0, tolerance_bps_hz, budget_name, budget, max_depth, chunk_pairs):
    """Validated inputs of a search: (uav (N, 3), model, rates, chunk size, slot indices (N,))."""
    uav, theta, p, g0 = _check_inputs(system, uav_m, theta, p_w, g0, tolerance_bps_hz, budget_name, budget, max_depth,
                                      chunk_pairs)
    model = _build_model(system, uav, theta)
    rates = _Rates(p * g0, float(system.jammer_power_w), float(system.noise_w))
    return uav, model, rates, _chunk_pairs(model, chunk_pairs), np.arange(len(uav))


def certify_per_slot(system: "System", uav_m, theta, p_w, g0, tolerance_bps_hz: float = 1e-3, *,
                     seed_points_m=None, max_boxes_per_slot: int = 500_000, max_depth: int = 40,
                     chunk_pairs: int | None = None) -> PerSlotCertificate:
    """Per-slot worst jammer position min_x r_n(x) over the admissible region, for every slot, certified.

    system: the resolved system (:class:`irs_lib.model.system.System`).
    uav_m (N, 3) metres: q[1..N]; theta (N, L) rad; p_w (N,) W; g0 (N,) linear signal gain.
    tolerance_bps_hz: each slot stops when worst_rate - rate_lower_bound <= tolerance.
    seed_points_m: optional starting positions, (K, 3) for all slots or (N, K, 3) per slot (e.g. the
    evaluator's candidates); inadmissible ones are ignored. Defaults to deterministic samples of the
    volume and every boundary surface; each slot's closest admissible point to the UAV is always added.
    max_boxes_per_slot, max_depth: the budget; a slot that exhausts it keeps its bracket and is
    reported with slot_converged False (never a silent claim). chunk_pairs: (slot, box) pairs bounded
    at once (default: CHUNK_ELEMENTS / L), which caps the memory.
    """
    uav, model, rates, chunk, slots = _prepare(system, uav_m, theta, p_w, g0, tolerance_bps_hz, "max_boxes_per_slot",
                                               max_boxes_per_slot, max_depth, chunk_pairs)
    n = len(uav)
    inc = _SlotIncumbents(n, rates, tolerance_bps_hz)
    boxes = np.zeros(n, dtype=np.int64)
    iterations = np.zeros(n, dtype=np.int64)
    settled_ub = np.full(n, -np.inf)          # max bound over pruned or unresolved boxes

    if model.region.radius_m == 0.0:          # one admissible point: the exact gain there
        centre = np.broadcast_to(model.region.center_m, (n, 3))
        if not np.all(model.region.admissible(centre)):
            raise ConfigError("jammer_irs_min_distance_m: the admissible region is empty (D_m = 0 and the centre is excluded)")
        g = _evaluate_chunked(model, slots, centre.copy(), chunk)
        inc.offer(slots, g, centre.copy())
        settled_ub = g.copy()
    else:
        seeds = _seed_array(model, seed_points_m, n)
        k = seeds.shape[1]
        seed_slot = np.repeat(slots, k)
        seed_pts = seeds.reshape(-1, 3)
        inc.offer(seed_slot, _evaluate_chunked(model, seed_slot, seed_pts, chunk), seed_pts)

        stack = _BoxStack()
        lo0, hi0 = _initial_boxes(model.region)
        b0 = len(lo0)

        def bound_and_push(slot, lo, hi, depth):
            for s in range(0, len(slot), chunk):
                sl, l, h, dp = slot[s: s + chunk], lo[s: s + chunk], hi[s: s + chunk], depth[s: s + chunk]
                meet = _meets_region(model, l, h)
                sl, l, h, dp = sl[meet], l[meet], h[meet], dp[meet]
                bb = _box_bounds(model, sl, l, h)
                ub, g_pt, pt = bb.ub, bb.g_point, bb.point_m
                np.add.at(boxes, sl, 1)
                inc.offer(sl, g_pt, pt)
                live = ub > inc.threshold[sl]
                np.maximum.at(settled_ub, sl[~live], ub[~live])
                stack.push(l[live], h[live], sl[live], ub[live], dp[live])

        bound_and_push(np.repeat(slots, b0), np.tile(lo0, (n, 1)), np.tile(hi0, (n, 1)), np.zeros(n * b0, dtype=np.int32))
        while stack.size:
            lo, hi, sl, ub, depth = stack.pop(max(1, chunk // 8))
            live = ub > inc.threshold[sl]
            unresolved = live & ~(_within_budget(boxes, sl, live & (depth < max_depth), max_boxes_per_slot))
            done = ~live | unresolved
            np.maximum.at(settled_ub, sl[done], ub[done])
            keep = ~done
            if not np.any(keep):
                continue
            iterations[np.unique(sl[keep])] += 1
            lo_c, hi_c, parent = _split_octants(lo[keep], hi[keep])
            bound_and_push(sl[keep][parent], lo_c, hi_c, depth[keep][parent] + 1)

    if not np.all(np.isfinite(inc.gain)):
        raise ConfigError("jammer_irs_min_distance_m: no admissible jammer position found (the region is empty or too thin)")
    gain_ub = np.maximum(settled_ub, inc.gain)
    worst_rate = rates.rate(slots, inc.gain)
    rate_lb = rates.rate(slots, gain_ub)
    return PerSlotCertificate(
        worst_gain=inc.gain, worst_jammer_m=inc.point_m, gain_upper_bound=gain_ub,
        worst_rate_bps_hz=worst_rate, rate_lower_bound_bps_hz=rate_lb,
        boxes_explored=boxes, iterations=iterations,
        slot_converged=worst_rate - rate_lb <= tolerance_bps_hz, tolerance_bps_hz=float(tolerance_bps_hz),
    )


# ---------------------------------------------------------------------------------------------
# static branch and bound
# ---------------------------------------------------------------------------------------------
def _static_box_bounds(model: _Model, rates: _Rates, lo_m: np.ndarray, hi_m: np.ndarray):
    """Lower bounds on the average rate (1/N) sum_n r_n(x) over each box's admissible points, and an incumbent.

    lo_m, hi_m (B, 3). Returns (lb (B,), lb_envelope (B,), lb_taylor (B,), value (B,), point_m (B, 3)):
    lb = max(lb_envelope, lb_taylor) with lb_envelope = (1/N) sum_n r_n(UB_n(box)) and lb_taylor the
    second-order bound on the average itself (-inf where a Hessian bound is infinite); value is the
    average rate at the admissible point point_m (inf where none was found).
    """
    n = len(rates.signal_w)
    b = len(lo_m)
    slot = np.tile(np.arange(n), b)
    bb = _box_bounds(model, slot, np.repeat(lo_m, n, axis=0), np.repeat(hi_m, n, axis=0), slots_tiled=True)
    lb_env = rates.rate(slot, bb.ub).reshape(b, n).mean(axis=1)
    lb_taylor = _static_taylor_lower_bound(rates, slot, bb, 0.5 * (hi_m - lo_m))
    has_point = np.isfinite(bb.g_point[::n])
    value = rates.rate(slot, np.where(np.isfinite(bb.g_point), bb.g_point, 0.0)).reshape(b, n).mean(axis=1)
    return np.maximum(lb_env, lb_taylor), lb_env, lb_taylor, np.where(has_point, value, np.inf), bb.point_m[::n]


def _static_taylor_lower_bound(rates: _Rates, slot: np.ndarray, bb: _BoxBounds, half_m: np.ndarray) -> np.ndarray:
    """Second-order lower bound on (1/N) sum_n r_n(x) over each box; bb holds box-major pairs (B * N),
    half_m (B, 3) the half-widths. -inf where a slot's Hessian bound is infinite."""
    n = len(slot) // len(half_m)
    r2 = np.repeat(np.einsum("bk,bk->b", half_m, half_m), n)
    lin = np.einsum("pk,pk->p", np.abs(bb.grad_g), np.repeat(half_m, n, axis=0))
    with np.errstate(invalid="ignore"):
        g_low = np.maximum(bb.g_centre - lin - 0.5 * bb.hess_g * r2, 0.0)
        grad_sup = np.linalg.norm(bb.grad_g, axis=-1) + bb.hess_g * np.sqrt(r2)
        d1_low, d2_low = rates.derivatives(slot, g_low)
        hess_r = np.abs(d1_low) * bb.hess_g + d2_low * grad_sup**2
        d1, _ = rates.derivatives(slot, bb.g_centre)
        grad_r = (d1[:, None] * bb.grad_g).reshape(-1, n, 3).mean(axis=1)             # (B, 3)
        mean_r = rates.rate(slot, bb.g_centre).reshape(-1, n).mean(axis=1)
        curv = hess_r.reshape(-1, n).mean(axis=1)
        lb = mean_r - np.einsum("bk,bk->b", np.abs(grad_r), half_m) - 0.5 * curv * r2[::n]
    return np.where(np.isfinite(lb), lb, -np.inf)


def certify_static(system: "System", uav_m, theta, p_w, g0, tolerance_bps_hz: float = 1e-3, *,
                   seed_points_m=None, max_boxes: int = 500_000, max_depth: int = 40,
                   chunk_pairs: int | None = None) -> StaticCertificate:
    """One jammer position for the whole flight minimising (1/N) sum_n r_n(x), certified.

    Arguments as :func:`certify_per_slot` (seed_points_m: (K, 3) positions); a box's lower bound on
    the average rate is (1/N) sum_n r_n(UB_n(box)); the search stops when the found average rate minus
    the lower bound is <= tolerance_bps_hz, or reports converged False when max_boxes or max_depth
    runs out first.
    """
    uav, model, rates, chunk, slots = _prepare(system, uav_m, theta, p_w, g0, tolerance_bps_hz, "max_boxes",
                                               max_boxes, max_depth, chunk_pairs)
    n = len(uav)
    boxes_per_chunk = max(1, chunk // n)

    def average_rates(g_pairs):                                    # (B * N,) box-major -> (B,)
        return np.mean(rates.rate(np.tile(slots, len(g_pairs) // n), g_pairs).reshape(-1, n), axis=1)

    best = {"rate": np.inf, "point": np.full(3, np.nan)}

    def offer(values, points):
        i = int(np.argmin(values)) if len(values) else -1
        if i >= 0 and values[i] < best["rate"]:
            best["rate"], best["point"] = float(values[i]), points[i].copy()

    if model.region.radius_m == 0.0:
        centre = model.region.center_m[None, :]
        if not model.region.admissible(centre)[0]:
            raise ConfigError("jammer_irs_min_distance_m: the admissible region is empty (D_m = 0 and the centre is excluded)")
        value = average_rates(_evaluate_chunked(model, slots, np.repeat(centre, n, axis=0), chunk))
        return StaticCertificate(centre[0].copy(), float(value[0]), float(value[0]), 1, 0, True, float(tolerance_bps_hz))

    if seed_points_m is None:
        seeds = _default_seeds(model.region)
    else:
        seeds = np.asarray(seed_points_m, dtype=float)
        if seeds.ndim != 2 or seeds.shape[1] != 3:
            raise ConfigError(f"seed_points_m: expected (K, 3) positions, got shape {seeds.shape}")
    seeds = seeds[model.region.admissible(seeds)]
    for s in range(0, len(seeds), boxes_per_chunk):
        pts = seeds[s: s + boxes_per_chunk]
        g = _evaluate_chunked(model, np.tile(slots, len(pts)), np.repeat(pts, n, axis=0), chunk)
        offer(average_rates(g), pts)

    tol = tolerance_bps_hz * (1.0 - PRUNE_SAFETY)
    state = {"boxes": 0, "settled_lb": np.inf, "iterations": 0}
    stack = _BoxStack()

    def bound_and_push(lo, hi, depth):
        for s in range(0, len(lo), boxes_per_chunk):
            l, h, dp = lo[s: s + boxes_per_chunk], hi[s: s + boxes_per_chunk], depth[s: s + boxes_per_chunk]
            meet = _meets_region(model, l, h)
            l, h, dp = l[meet], h[meet], dp[meet]
            if len(l) == 0:
                continue
            lb, _, _, value, pt = _static_box_bounds(model, rates, l, h)
            state["boxes"] += len(l)
            offer(value, pt)
            live = lb < best["rate"] - tol
            if np.any(~live):
                state["settled_lb"] = min(state["settled_lb"], float(np.min(lb[~live])))
            stack.push(l[live], h[live], np.full(int(live.sum()), -1, dtype=np.int32), lb[live], dp[live])

    lo0, hi0 = _initial_boxes(model.region)
    bound_and_push(lo0, hi0, np.zeros(len(lo0), dtype=np.int32))
    while stack.size:
        lo, hi, _, lb, depth = stack.pop(max(1, boxes_per_chunk // 8))
        live = lb < best["rate"] - tol
        used = np.array([state["boxes"]])
        unresolved = live & ~_within_budget(used, np.zeros(len(lb), dtype=np.int64), live & (depth < max_depth), max_boxes)
        done = ~live | unresolved
        if np.any(done):
            state["settled_lb"] = min(state["settled_lb"], float(np.min(lb[done])))
        keep = ~done
        if not np.any(keep):
            continue
        state["iterations"] += 1
        lo_c, hi_c, parent = _split_octants(lo[keep], hi[keep])
        bound_and_push(lo_c, hi_c, depth[keep][parent] + 1)

    if not np.isfinite(best["rate"]):
        raise ConfigError("jammer_irs_min_distance_m: no admissible jammer position found (the region is empty or too thin)")
    lower = min(state["settled_lb"], best["rate"])
    return StaticCertificate(best["point"], best["rate"], lower, state["boxes"], state["iterations"],
                             best["rate"] - lower <= tolerance_bps_hz, float(tolerance_bps_hz))


def certify_worst_case(system: "System", uav_m, theta, p_w, g0, tolerance_bps_hz: float = 1e-3, *,
                       seed_points_m=None, max_boxes_per_slot: int = 500_000, max_boxes: int = 500_000,
                       max_depth: int = 40, chunk_pairs: int | None = None) -> WorstCaseCertificate:
    """Both certificates: the per-slot search first, then the static one seeded with the per-slot worst
    positions; the static position is finally offered to every slot, so that
    per_slot.rate_lower_bound <= per_slot.worst_rate (mean) <= static.worst_rate holds exactly.
    seed_points_m: (K, 3) positions for both searches (default: deterministic samples)."""
    kw = dict(max_depth=max_depth, chunk_pairs=chunk_pairs)
    per_slot = certify_per_slot(system, uav_m, theta, p_w, g0, tolerance_bps_hz, seed_points_m=seed_points_m,
                                max_boxes_per_slot=max_boxes_per_slot, **kw)
    region = JammerRegion.from_system(system)
    base = _default_seeds(region) if seed_points_m is None or region.radius_m == 0.0 else np.asarray(seed_points_m, dtype=float)
    static_seeds = np.concatenate([base.reshape(-1, 3), per_slot.worst_jammer_m])
    static = certify_static(system, uav_m, theta, p_w, g0, tolerance_bps_hz, seed_points_m=static_seeds,
                            max_boxes=max_boxes, **kw)
    # the static position is admissible: a candidate of every slot
    uav, theta_a = np.asarray(uav_m, dtype=float), np.asarray(theta, dtype=float)
    model = _build_model(system, uav, theta_a)
    n = len(uav)
    slots = np.arange(n)
    g_static = _evaluate_chunked(model, slots, np.repeat(static.jammer_m[None, :], n, axis=0), _chunk_pairs(model, chunk_pairs))
    better = g_static > per_slot.worst_gain
    gain = np.where(better, g_static, per_slot.worst_gain)
    point = np.where(better[:, None], static.jammer_m[None, :], per_slot.worst_jammer_m)
    gain_ub = np.maximum(per_slot.gain_upper_bound, gain)
    rates = _Rates(np.asarray(p_w, dtype=float) * np.asarray(g0, dtype=float), float(system.jammer_power_w), float(system.noise_w))
    worst_rate = rates.rate(slots, gain)
    rate_lb = rates.rate(slots, gain_ub)
    per_slot = PerSlotCertificate(
        worst_gain=gain, worst_jammer_m=point, gain_upper_bound=gain_ub, worst_rate_bps_hz=worst_rate,
        rate_lower_bound_bps_hz=rate_lb, boxes_explored=per_slot.boxes_explored, iterations=per_slot.iterations,
        slot_converged=worst_rate - rate_lb <= tolerance_bps_hz, tolerance_bps_hz=per_slot.tolerance_bps_hz,
    )
    return WorstCaseCertificate(per_slot=per_slot, static=static)
