"""The far-field channel (eq. 6-8) as a :class:`~irs_lib.evaluation.certify.gain_bound.GainBound`: the
jamming gain at points and its certified upper bound over a box (docs/certified_worst_case.md,
sections 1-5). Over a box

    g_n(x) <= a_max^2 + b_max^2 F_max^2 + 2 (a b)_ext X,

with a = sqrt(rho)/d_mu, b = sqrt(rho)/d_mr at the box's extreme admissible distances, F_max a bound
on the centred array factor |AF_c| (value and gradient at the box centre plus a curvature term), and
X a bound on Re(e^{j kappa s(x)} AF_c(u(x))) from the range of the path-length phase s over the box
(the envelope bound, eq. 3); a second-order Taylor bound (eq. 4) with the curvature from jets is
the other. The bound is the smaller of the two and tends to the exact gain as the box shrinks.

Everything is vectorised over (slot, box) pairs; the callers evaluate it in chunks of bounded size.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from irs_lib.evaluation.certify.boxes import box_farthest_m, box_nearest_m, project_admissible, unit_and_distance
from irs_lib.evaluation.certify.gain_bound import ROUNDING_ALLOWANCE, BoxBounds, cascade_sign
from irs_lib.evaluation.certify.jets import SQRT3, Jet, inverse_distance_jet, max_cos, unit_deviation
from irs_lib.model.channels import element_indices, irs_channel
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System

DENSE_PAIRS = 2          # the (slot, box) grid is formed whole where the pairs fill at least half of it


@dataclass(frozen=True)
class FarFieldGain:
    """What the far-field gains and bounds read, precomputed once per design. Per-slot arrays have a
    leading N axis.

    weights (N, L): c_l = h_ru,l[n] e^{j theta_l[n]} (l = ix * Lz + iz); the reflected jamming amplitude is
    sqrt(rho)/d_mr e^{j sigma kappa (d_mr + v.u)} AF_c(u_x, u_z) with the centred array factor
    AF_c(phi) = sum_l c_l e^{j sigma k (ixc_l phi_x + izc_l phi_z)}, ixc = ix - (Lx-1)/2, izc = iz - (Lz-1)/2,
    k = kappa * spacing, v = spacing * ((Lx-1)/2, 0, (Lz-1)/2) (the array centre from the reference element),
    and sigma = +1 for the paper's cascade convention (conj(h_mr,l)), -1 for the physical one (h_mr,l).
    """

    region: JammerRegion
    sqrt_rho: float
    wavenumber_rad_per_m: float          # kappa = 2 pi / lambda
    sign: float                          # sigma: +1 paper (conj(h_mr,l)), -1 physical (h_mr,l)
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

    @classmethod
    def from_design(cls, system: System, uav: np.ndarray, theta: np.ndarray) -> "FarFieldGain":
        """The model of one design: uav (N, 3) metres (q[1..N]), theta (N, L) rad."""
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
            lam_max, grad_bound, k_el = np.zeros(n), np.zeros(n), 0.0
            near_r, far_r, exclusion = np.inf, np.inf, 0.0
        return cls(
            region=region,
            sqrt_rho=float(np.sqrt(system.rho)),
            wavenumber_rad_per_m=kappa,
            sign=cascade_sign(system),
            element_wavenumber_rad=k_el,
            uav_m=uav,
            uav_hemisphere_near_m=region.closest_distance_m(uav),
            uav_hemisphere_far_m=region.farthest_distance_m(uav),
            irs_m=irs,
            exclusion_m=float(exclusion),
            irs_hemisphere_near_m=near_r,
            irs_hemisphere_far_m=far_r,
            centre_offset_m=(np.array([spacing * (lx - 1) / 2.0, 0.0, spacing * (lz - 1) / 2.0]) if has_irs
                             else np.zeros(3)),
            weights=weights,
            ixc=np.arange(lx) - (lx - 1) / 2.0,
            izc=np.arange(lz) - (lz - 1) / 2.0,
            weight_abs_sum=mag.sum(axis=1),
            af_curvature=k_el**2 * lam_max,
            af_gradient_bound=grad_bound,
        )

    def for_slots(self, idx: np.ndarray) -> "FarFieldGain":
        """The same design restricted to the slots idx (their order), for bounds on a subset of slots."""
        return replace(self, uav_m=self.uav_m[idx], uav_hemisphere_near_m=self.uav_hemisphere_near_m[idx],
                       uav_hemisphere_far_m=self.uav_hemisphere_far_m[idx], weights=self.weights[idx],
                       weight_abs_sum=self.weight_abs_sum[idx], af_curvature=self.af_curvature[idx],
                       af_gradient_bound=self.af_gradient_bound[idx])

    def gain(self, slot: np.ndarray, x_m: np.ndarray) -> np.ndarray:
        """g_slot[p](x_m[p]), (P,) linear; slot (P,) int, x_m (P, 3) metres."""
        return point_terms(self, slot, x_m, gradient=False).gain(self)

    def box_bounds(self, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray, slots_tiled: bool = False) -> BoxBounds:
        """Certified bounds on g_slot(x) over each box [lo, hi], and an incumbent: :func:`far_field_box_bounds`."""
        return far_field_box_bounds(self, slot, lo_m, hi_m, slots_tiled)

    def box_bounds_shared(self, lo_m: np.ndarray, hi_m: np.ndarray, active: np.ndarray):
        """The bounds of the boxes (B, 3) for the slots active on each, active (B, N) bool, each box's own terms
        (its IRS geometry, the array factor's exponentials, its admissible point) once. Returns (BoxBounds of
        the P active pairs, box (P,), slot (P,)), the pairs in slot-major order; the same bounds as
        :meth:`box_bounds` of the pairs (to rounding)."""
        slot, box = np.nonzero(active.T)
        return far_field_box_bounds(self, slot, lo_m, hi_m, box=box), box, slot


# ---------------------------------------------------------------------------------------------
# the amplitude at points (value, and the array factor's gradient for the bounds)
# ---------------------------------------------------------------------------------------------
@dataclass
class PointTerms:
    """Terms of h_n(x) = D + F at P (slot, point) pairs; every array has a leading P axis."""

    d_mu_m: np.ndarray          # (P,) UAV distance
    u_mu: np.ndarray            # (P, 3) unit vector UAV -> x
    d_mr_m: np.ndarray          # (P,) IRS distance (inf without IRS)
    u_mr: np.ndarray            # (P, 3) unit vector IRS -> x
    af: np.ndarray              # (P,) AF_c(u_x, u_z)
    af_grad: np.ndarray | None  # (P, 2) d AF_c / d(phi_x, phi_z)
    phase_rad: np.ndarray       # (P,) kappa (d_mu + sigma (d_mr + v.u_mr)) + arg AF_c: the relative phase of F and D
    d_mr_points_m: np.ndarray | None = None     # (B,) d_mr at the points themselves (with box=: one per box)
    u_mr_points: np.ndarray | None = None       # (B, 3) u_mr at the points themselves

    def gain(self, model: FarFieldGain) -> np.ndarray:
        """|D + F|^2 = a^2 + b^2 |AF_c|^2 + 2 a b |AF_c| cos(phase), (P,) (eq. 1 of the note)."""
        a = model.sqrt_rho / self.d_mu_m
        if not model.has_irs:
            return a * a
        b_af = model.sqrt_rho / self.d_mr_m * np.abs(self.af)
        return a * a + b_af * b_af + 2.0 * a * b_af * np.cos(self.phase_rad)


def array_factor(model: FarFieldGain, slot: np.ndarray, u_mr: np.ndarray, gradient: bool, slots_tiled: bool,
                 box: np.ndarray | None = None):
    """AF_c at the direction cosines of u_mr (P, 3) for slot[p], and its gradient (P, 2) if asked.

    slots_tiled: the pairs are box-major blocks holding every slot once (slot = tile(arange(N), B)) with
    one direction per block; then the weights multiply as one (N Lx, Lz) @ (Lz, B) product instead of
    being gathered per pair. box (P,): u_mr holds one direction per box (B, 3) and pair p is (slot[p], box[p]);
    the exponentials are formed once per box, and where the pairs fill at least 1/DENSE_PAIRS of the
    (slot, box) grid the weights multiply as that one product, from which the pairs are taken.
    """
    k, ixc, izc = model.element_wavenumber_rad, model.ixc, model.izc
    if model.sign < 0.0:
        k = -k
    lx, lz = len(ixc), len(izc)
    n = len(model.weights)
    rows = u_mr[::n] if slots_tiled and box is None else u_mr
    ex = np.exp(1j * k * rows[:, 0:1] * ixc)                                 # (R, Lx)
    ez = np.exp(1j * k * rows[:, 2:3] * izc)                                 # (R, Lz)
    ez_all = np.stack([ez, ez * izc], axis=-1) if gradient else ez[..., None]  # (R, Lz, c)
    if slots_tiled or (box is not None and DENSE_PAIRS * len(slot) >= n * len(rows)):
        b, c = len(rows), ez_all.shape[-1]
        t = (model.weights.reshape(n * lx, lz) @ ez_all.transpose(1, 0, 2).reshape(lz, b * c))
        t = t.reshape(n, lx, b, c)                                            # (N, Lx, B, c)
    if slots_tiled:
        af = np.einsum("nibc,bi->bnc", t, ex).reshape(b * n, c)
        grad_x = np.einsum("nib,bi->bn", t[..., 0], ex * ixc).ravel() if gradient else None
    else:
        if box is None:
            t = _slot_products(model.weights.reshape(n, lx, lz), slot, ez_all)      # (P, Lx, c)
        elif DENSE_PAIRS * len(slot) >= n * len(rows):
            t = t[slot, :, box, :]                                                 # (P, Lx, c)
        else:
            t = _slot_products(model.weights.reshape(n, lx, lz), slot, ez_all[box])
        ex = ex if box is None else ex[box]
        af = np.einsum("pic,pi->pc", t, ex)
        grad_x = np.einsum("pi,pi->p", t[..., 0], ex * ixc) if gradient else None
    if not gradient:
        return af[:, 0], None
    return af[:, 0], 1j * k * np.stack([grad_x, af[:, 1]], axis=-1)


def _slot_products(weights: np.ndarray, slot: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """weights[slot[p]] @ rows[p] for every pair, (P, Lx, c), without gathering the weights: the pairs are
    taken slot by slot (one broadcast product per slot). weights (N, Lx, Lz), rows (P, Lz, c)."""
    order = np.argsort(slot, kind="stable")
    sorted_slot = slot[order]
    cut = np.flatnonzero(np.r_[True, sorted_slot[1:] != sorted_slot[:-1], True])
    out = np.empty((len(slot), weights.shape[1], rows.shape[2]), dtype=complex)
    for a, b in zip(cut[:-1], cut[1:]):
        sel = order[a:b]
        out[sel] = np.matmul(weights[sorted_slot[a]], rows[sel])
    return out


def point_terms(model: FarFieldGain, slot: np.ndarray, x_m: np.ndarray, gradient: bool,
                slots_tiled: bool = False, box: np.ndarray | None = None) -> PointTerms:
    """Terms of the jamming amplitude for slot[p] at x_m[p]; slot (P,) int, x_m (P, 3).
    slots_tiled: see :func:`array_factor` (x_m constant within each block of N pairs). box (P,): x_m holds one
    point per box (B, 3) and pair p is (slot[p], x_m[box[p]]); the IRS geometry is formed once per point."""
    pair_x = x_m if box is None else x_m[box]
    u_mu, d_mu = unit_and_distance(pair_x, model.uav_m[slot])
    p = len(slot)
    if not model.has_irs:
        zeros = np.zeros(p)
        return PointTerms(d_mu, u_mu, np.full(p, np.inf), np.zeros((p, 3)), zeros.astype(complex),
                          np.zeros((p, 2), dtype=complex) if gradient else None, zeros)
    u_mr_x, d_mr_x = unit_and_distance(x_m, model.irs_m)
    af, af_grad = array_factor(model, slot, u_mr_x, gradient, slots_tiled, box)
    u_mr, d_mr = (u_mr_x, d_mr_x) if box is None else (u_mr_x[box], d_mr_x[box])
    path = signed_path_m(model, d_mu, d_mr, u_mr @ model.centre_offset_m)
    phase = model.wavenumber_rad_per_m * path + np.angle(af)
    return PointTerms(d_mu, u_mu, d_mr, u_mr, af, af_grad, phase, d_mr_x, u_mr_x)


def signed_path_m(model: FarFieldGain, d_mu: np.ndarray, d_mr: np.ndarray, v_u: np.ndarray) -> np.ndarray:
    """s = d_mu + sigma (d_mr + v.u_mr), metres (P,): the path length whose phase kappa s separates the
    reflected jamming from the direct one."""
    if model.sign > 0.0:
        return d_mu + d_mr + v_u
    return d_mu - d_mr - v_u


# ---------------------------------------------------------------------------------------------
# the bound over a box
# ---------------------------------------------------------------------------------------------
def far_field_box_bounds(model: FarFieldGain, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray,
                         slots_tiled: bool = False, box: np.ndarray | None = None) -> BoxBounds:
    """Certified bounds on g_slot(x) over each box [lo, hi] (slot (P,) int, lo_m/hi_m (P, 3)), and an incumbent.

    box (P,): lo_m/hi_m hold the boxes (B, 3) and pair p is (slot[p], box box[p]); what depends on the box
    alone (its IRS distances and geometry, the array factor's exponentials, its admissible point) is formed
    once per box (:meth:`FarFieldGain.box_bounds_shared`). slots_tiled (the static search's pairs: box-major
    blocks holding every slot once, each block one box repeated) is taken the same way, one box per block.
    ub = min(envelope bound (eq. 3), second-order Taylor bound (eq. 4)); both are derived in
    docs/certified_worst_case.md.
    """
    if slots_tiled and box is None:      # one box per block of N pairs: its own terms once
        n = len(model.weights)
        lo_m, hi_m = lo_m[::n], hi_m[::n]
        box = np.repeat(np.arange(len(lo_m)), n)

    def at(a):          # a box's value at each pair
        return a if box is None else a[box]

    x0_box = 0.5 * (lo_m + hi_m)
    half_box = 0.5 * (hi_m - lo_m)
    radius_box = np.sqrt(np.einsum("pk,pk->p", half_box, half_box))
    t = point_terms(model, slot, x0_box, gradient=True, slots_tiled=slots_tiled, box=box)
    lo_p, hi_p, half, radius = at(lo_m), at(hi_m), at(half_box), at(radius_box)
    r2 = radius * radius
    q = model.uav_m[slot]
    sr, kappa = model.sqrt_rho, model.wavenumber_rad_per_m

    d_mu_box = box_nearest_m(q, lo_p, hi_p)
    a_max = sr / np.maximum(np.maximum(d_mu_box, model.uav_hemisphere_near_m[slot]), 1e-300)
    a_min = sr / np.minimum(box_farthest_m(q, lo_p, hi_p), model.uav_hemisphere_far_m[slot])
    a0 = sr / t.d_mu_m
    grad_a = -sr * t.u_mu / t.d_mu_m[:, None] ** 2
    jet_a = inverse_distance_jet(sr, d_mu_box)
    if not model.has_irs:
        ub_env = a_max * a_max
        g_centre = a0 * a0
        grad_g = 2.0 * a0[:, None] * grad_a
        jet_g = jet_a * jet_a
        scale = a_max * a_max
    else:
        r = model.irs_m
        d_mr_nearest = box_nearest_m(r, lo_m, hi_m)                                     # per box
        d_mr_lo_box = np.maximum(np.maximum(d_mr_nearest, model.exclusion_m), model.irs_hemisphere_near_m)
        d_mr_box, d_mr_lo = at(d_mr_nearest), at(d_mr_lo_box)
        b_max = sr / np.maximum(d_mr_lo, 1e-300)
        b_min = at(sr / np.minimum(box_farthest_m(r, lo_m, hi_m), model.irs_hemisphere_far_m))
        h_curv = model.af_curvature[slot]
        af_abs = np.abs(t.af)
        grad_af_norm = np.sqrt(np.sum(np.abs(t.af_grad) ** 2, axis=-1))

        # envelope bound: the array factor over the admissible points (value, gradient, curvature at u0);
        # its first-order change is bounded both in phi (|g_0| du) and along the box's axes (eq. 2b)
        u_x, d_x = t.u_mr_points, t.d_mr_points_m                                      # per box
        proj_x = at((np.array([1.0, 0.0, 0.0]) - u_x[:, 0:1] * u_x) / d_x[:, None])
        proj_z = at((np.array([0.0, 0.0, 1.0]) - u_x[:, 2:3] * u_x) / d_x[:, None])
        grad_af = t.af_grad[:, 0:1] * proj_x + t.af_grad[:, 1:2] * proj_z             # (P, 3) complex
        du = at(unit_deviation(radius_box, d_mr_lo_box, d_x))
        with np.errstate(divide="ignore", invalid="ignore"):
            lin_af = np.einsum("pk,pk->p", np.abs(grad_af), half) + grad_af_norm * r2 / (SQRT3 * d_mr_box**2)
        lin_af = np.where(d_mr_box > 0.0, np.minimum(lin_af, grad_af_norm * du), grad_af_norm * du)
        af_dev = lin_af + 0.5 * h_curv * du * du
        af_max = np.minimum(af_abs + af_dev, model.weight_abs_sum[slot])
        # ... and the path length s = d_mu + d_mr + v.u_mr: linear part at x0 plus remainders
        v = model.centre_offset_m
        v_norm = float(np.sqrt(v @ v))
        grad_mr = at(u_x + (v[None, :] - (u_x @ v)[:, None] * u_x) / d_x[:, None])
        grad_s = t.u_mu + grad_mr if model.sign > 0.0 else t.u_mu - grad_mr
        lin = np.einsum("pk,pk->p", np.abs(grad_s), half)
        with np.errstate(divide="ignore", invalid="ignore"):
            rem_v = v_norm * r2 / (SQRT3 * d_mr_box**2)
            if model.sign > 0.0:        # d_mu and d_mr are convex: their remainders are >= 0 (G3)
                dev_hi = lin + 0.5 * r2 / d_mu_box + 0.5 * r2 / d_mr_box + rem_v
                dev_lo = -lin - rem_v
            else:                       # s = d_mu - d_mr - v.u: the d_mr remainder enters with its sign
                dev_hi = lin + 0.5 * r2 / d_mu_box + rem_v
                dev_lo = -lin - 0.5 * r2 / d_mr_box - rem_v
        smooth = (d_mr_box > 0.0) & (d_mu_box > 0.0)
        dev_hi, dev_lo = np.where(smooth, dev_hi, 0.0), np.where(smooth, dev_lo, 0.0)
        cos_max = np.where(smooth, max_cos(t.phase_rad + kappa * dev_lo, t.phase_rad + kappa * dev_hi), 1.0)
        cross = np.minimum(af_abs * cos_max + af_dev, af_max)
        ab = np.where(cross >= 0.0, a_max * b_max, a_min * b_min)
        # a box that reaches the IRS (no exclusion ball) has b_max near 1/1e-300: the bound is +inf there, which
        # is valid (such a box is split until the budget ends, never pruned) and NaN-free (nothing subtracts it)
        with np.errstate(over="ignore"):
            ub_env = a_max * a_max + (b_max * af_max) ** 2 + 2.0 * ab * cross
            scale = (a_max + b_max * af_max) ** 2

        # exact gradient at x0 of g = |a + b E A|, E = e^{j kappa s}, A = AF_c(u(x))
        b0 = sr / t.d_mr_m
        e0 = np.exp(1j * kappa * signed_path_m(model, t.d_mu_m, t.d_mr_m, t.u_mr @ v))     # E at x0
        e_a = e0 * t.af
        grad_b = -sr * t.u_mr / t.d_mr_m[:, None] ** 2
        h0 = a0 + b0 * e_a
        grad_h = grad_a + e_a[:, None] * grad_b + (b0 * e0)[:, None] * (1j * kappa * t.af[:, None] * grad_s + grad_af)
        g_centre = np.abs(h0) ** 2
        grad_g = 2.0 * np.real(np.conj(h0)[:, None] * grad_h)

        # jets over the whole box (the Taylor segment x0 -> x may leave the admissible region)
        dub_mu = unit_deviation(radius, d_mu_box, t.d_mu_m)
        dub_mr = at(unit_deviation(radius_box, d_mr_nearest, d_x))
        with np.errstate(divide="ignore", invalid="ignore"):
            u_sum = t.u_mu + t.u_mr if model.sign > 0.0 else t.u_mu - t.u_mr
            s1 = np.minimum(2.0, np.linalg.norm(u_sum, axis=-1) + dub_mu + dub_mr) + v_norm / d_mr_box
            s2 = 1.0 / d_mu_box + 1.0 / d_mr_box + v_norm * (2.0 / SQRT3) / d_mr_box**2
            g1 = np.minimum(grad_af_norm + h_curv * dub_mr, model.af_gradient_bound[slot])
            af_box = np.minimum(af_abs + grad_af_norm * dub_mr + 0.5 * h_curv * dub_mr**2, model.weight_abs_sum[slot])
            jet_af = Jet(af_box, g1 / d_mr_box, (h_curv + (2.0 / SQRT3) * g1) / d_mr_box**2)
        jet_e = Jet(np.ones_like(s1), kappa * s1, kappa**2 * s1**2 + kappa * s2)
        jet_b = inverse_distance_jet(sr, d_mr_box)
        jet_reflected = jet_b * jet_af
        jet_cross = jet_a * jet_b * jet_e * jet_af
        jet_g = jet_a * jet_a + jet_reflected * jet_reflected + jet_cross + jet_cross

    with np.errstate(invalid="ignore"):
        hess_g = np.where(np.isfinite(jet_g.d2), jet_g.d2, np.inf)
        ub_taylor = g_centre + np.einsum("pk,pk->p", np.abs(grad_g), half) + 0.5 * hess_g * r2
    ub_taylor = np.where(np.isfinite(ub_taylor), ub_taylor, np.inf)
    ub = np.minimum(ub_env, ub_taylor) + ROUNDING_ALLOWANCE * scale

    # incumbent: the centre where it lies in the region, else its projection onto it (evaluated separately)
    g_point = t.gain(model)
    point_box, ok_box = project_admissible(model.region, x0_box)
    moved_box = ok_box & np.any(point_box != x0_box, axis=1)
    g_point[~at(ok_box)] = -np.inf
    sel = np.nonzero(at(moved_box))[0]
    if len(sel):
        if box is None:
            g_point[sel] = point_terms(model, slot[sel], point_box[sel], gradient=False).gain(model)
        else:
            need, inverse = np.unique(box[sel], return_inverse=True)
            g_point[sel] = point_terms(model, slot[sel], point_box[need], gradient=False, box=inverse).gain(model)
    return BoxBounds(ub, ub_env, ub_taylor, g_centre, grad_g, hess_g, g_point, at(point_box))
