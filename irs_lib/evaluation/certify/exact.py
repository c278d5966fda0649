"""The exact (spherical-wave) channel as a :class:`~irs_lib.evaluation.certify.gain_bound.GainBound`: the
jamming gain at points and its certified upper bound over a box (docs/certified_worst_case.md, section 10).

Every element l sits at its own position p_l = p_c + o_l (p_c the array centre) and the jammer at x sees it
at its own distance d_l(x) = |x - p_l|. With the direct path's phase taken out, the jamming amplitude is

    h~(x) = a(x) + E(x) B(x),   a = sqrt(rho)/d_mu,   E = e^{j kappa s},   s = d_mu + sigma d_c,
    B(x) = sum_l w_l e^{j sigma kappa (d_l - d_c)} / d_l,   w_l = sqrt(rho) h_ru,l[n] e^{j theta_l[n]},

with d_c = |x - p_c| and sigma = +1 for the paper's cascade convention (conj(h_mr,l)), -1 for the physical
one (h_mr,l). E carries the common phase of the reflected paths and B the slowly varying rest; the bounds
are those of the far-field model (an envelope bound and a second-order Taylor bound) with the array factor
replaced by B and its derivatives bounded element by element (distance ranges, phase ranges, jets).

Everything is vectorised over (slot, box) pairs and over the L elements; the callers evaluate it in chunks
of bounded size (each pair holds a few length-L rows).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify.boxes import (
    admissible_floor_m,
    box_farthest_m,
    box_nearest_m,
    project_admissible,
    unit_and_distance,
)
from irs_lib.evaluation.certify.gain_bound import ROUNDING_ALLOWANCE, BoxBounds, cascade_sign
from irs_lib.evaluation.certify.jets import SQRT3, Jet, inverse_distance_jet, max_cos, unit_deviation
from irs_lib.model.exact import element_positions, exact_irs_channel
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System


@dataclass(frozen=True)
class ExactGain:
    """What the exact gains and bounds read, precomputed once per design; per-slot arrays have a leading N axis.

    centre_m (3,): the array centre p_c; offsets_m (L, 3): o_l = p_l - p_c (l = ix * Lz + iz);
    element_floor_m (L,): a lower bound on d_l over the admissible region (> 0: no element is admissible);
    weights (N, L): w_l = sqrt(rho) h_ru,l[n] e^{j theta_l[n]} with the exact UAV-element channel, and
    weight_max (N,) = max_l |w_l|, which scales the element sums of the jets (section 10.2); weight_columns
    (L, N) the weights transposed, the right factor of the per-element sums of every box's centre.
    """

    region: JammerRegion
    sqrt_rho: float
    wavenumber_rad_per_m: float          # kappa = 2 pi / lambda
    sign: float                          # sigma
    uav_m: np.ndarray                    # (N, 3)
    uav_hemisphere_near_m: np.ndarray    # (N,)
    uav_hemisphere_far_m: np.ndarray     # (N,)
    centre_m: np.ndarray                 # (3,)
    offsets_m: np.ndarray                # (L, 3)
    offset_norm_m: np.ndarray            # (L,) |o_l|
    element_floor_m: np.ndarray          # (L,)
    weights: np.ndarray                  # (N, L) complex
    weight_max: np.ndarray               # (N,)
    weight_columns: np.ndarray           # (L, N) complex

    rows_per_pair = 8                    # length-L rows a (slot, box) pair may hold: sizes the chunks
    shares_boxes = True                  # a box is bounded once for all its open slots (tiled_bounds: rows reused)

    @property
    def n_elements(self) -> int:
        return int(self.weights.shape[1])

    @classmethod
    def from_design(cls, system: System, uav: np.ndarray, theta: np.ndarray) -> "ExactGain":
        """The model of one design: uav (N, 3) metres (q[1..N]), theta (N, L) rad; the system has an IRS.

        Raises ConfigError when the admissible region reaches an element (there the exact gain is unbounded)."""
        if system.irs_m is None or system.n_elements == 0:
            raise ConfigError("scenario.irs: the exact gain bound needs an IRS (without one both models agree)")
        region = JammerRegion.from_system(system)
        pos = element_positions(system)
        centre = pos.mean(axis=0)
        floor = admissible_floor_m(region, pos)
        if not np.all(floor > 0.0):
            raise ConfigError("evaluation.jammer_irs_min_distance_m: the admissible region reaches an IRS element, "
                              "where the exact jamming gain is unbounded; keep the jammer at least r_min from "
                              "every element (evaluation.jammer_exclusion = every_element)")
        sqrt_rho = float(np.sqrt(system.rho))
        weights = sqrt_rho * np.exp(1j * theta) * exact_irs_channel(uav, system)
        offsets = pos - centre
        norm = np.sqrt(np.einsum("lk,lk->l", offsets, offsets))
        return cls(
            region=region,
            sqrt_rho=sqrt_rho,
            wavenumber_rad_per_m=2.0 * np.pi / float(system.wavelength_m),
            sign=cascade_sign(system),
            uav_m=uav,
            uav_hemisphere_near_m=region.closest_distance_m(uav),
            uav_hemisphere_far_m=region.farthest_distance_m(uav),
            centre_m=centre,
            offsets_m=offsets,
            offset_norm_m=norm,
            element_floor_m=floor,
            weights=weights,
            weight_max=np.max(np.abs(weights), axis=1),
            weight_columns=np.ascontiguousarray(weights.T),
        )

    def for_slots(self, idx: np.ndarray) -> "ExactGain":
        """The same design restricted to the slots idx (their order), for bounds on a subset of slots."""
        return replace(self, uav_m=self.uav_m[idx], uav_hemisphere_near_m=self.uav_hemisphere_near_m[idx],
                       uav_hemisphere_far_m=self.uav_hemisphere_far_m[idx], weights=self.weights[idx],
                       weight_max=self.weight_max[idx], weight_columns=np.ascontiguousarray(self.weights[idx].T))

    def gain(self, slot: np.ndarray, x_m: np.ndarray) -> np.ndarray:
        """g_slot[p](x_m[p]), (P,) linear; slot (P,) int, x_m (P, 3) metres."""
        u_mu, d_mu = unit_and_distance(x_m, self.uav_m[slot])
        geo = element_geometry(self, x_m)
        b0 = np.einsum("pl,pl->p", np.take(self.weights, slot, axis=0), geo.e)
        e0 = np.exp(1j * self.wavenumber_rad_per_m * (d_mu + self.sign * geo.d_c))
        h = self.sqrt_rho / d_mu + e0 * b0
        return h.real**2 + h.imag**2

    def box_bounds(self, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray, slots_tiled: bool = False) -> BoxBounds:
        """Certified bounds on g_slot(x) over each box [lo, hi], and an incumbent (:func:`exact_box_bounds`)."""
        return exact_box_bounds(self, slot, lo_m, hi_m, slots_tiled)

    def tiled_bounds(self, lo_m: np.ndarray, hi_m: np.ndarray, rows: "BoxRows | None" = None):
        """The bounds of every (box, slot) pair of the boxes (B, 3), box-major, and the boxes' :class:`BoxRows`
        (which depend on the boxes alone, so that a design restricted to other slots, :meth:`for_slots`, reuses
        them: rows, the :class:`BoxRows` of these boxes, if known). Returns (BoxBounds, BoxRows)."""
        n = len(self.weights)
        br = box_rows(self, lo_m, hi_m) if rows is None else rows
        return pair_bounds(self, np.tile(np.arange(n), len(lo_m)), np.repeat(np.arange(len(lo_m)), n), lo_m, hi_m,
                           tiled=True, rows=br), br

    def box_bounds_shared(self, lo_m: np.ndarray, hi_m: np.ndarray, active: np.ndarray):
        """The bounds of the boxes (B, 3) for the slots that are active on each, active (B, N) bool: each box's
        element geometry once, then its active pairs. Returns (BoxBounds of the P active pairs, box (P,),
        slot (P,)), the pairs in slot-major order."""
        slot, box = np.nonzero(active.T)
        return pair_bounds(self, slot, box, lo_m, hi_m), box, slot


@dataclass
class ElementGeometry:
    """The elements seen from R points (rows): d_c (R,) and u_c (R, 3) the distance and unit vector from the
    array centre; d (R, L) the element distances; e (R, L) = e^{j sigma kappa (d_l - d_c)} / d_l."""

    d_c: np.ndarray
    u_c: np.ndarray
    d: np.ndarray
    e: np.ndarray


def element_geometry(model: ExactGain, x_m: np.ndarray, out: np.ndarray | None = None) -> ElementGeometry:
    """:class:`ElementGeometry` at the points x_m (R, 3). d_l^2 = |y|^2 - 2 y.o_l + |o_l|^2 with y = x - p_c, and
    d_l - d_c = (|o_l|^2 - 2 y.o_l) / (d_l + d_c), so that the small phase differences carry no cancellation.
    out: an optional (R, L) complex array that receives e."""
    y = x_m - model.centre_m
    d_c = np.sqrt(np.einsum("pk,pk->p", y, y))
    yo2 = 2.0 * (y @ model.offsets_m.T) - model.offset_norm_m**2                     # 2 y.o_l - |o_l|^2
    d = np.sqrt(np.maximum(d_c[:, None] ** 2 - yo2, 0.0))
    e = np.empty(d.shape, dtype=complex) if out is None else out
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        yo2 *= (-model.sign * model.wavenumber_rad_per_m)
        yo2 /= d + d_c[:, None]                                                          # the phase, rad
        np.multiply(np.cos(yo2), inv, out=e.real)
        np.multiply(np.sin(yo2), inv, out=e.imag)
    return ElementGeometry(d_c, y / np.maximum(d_c, 1e-300)[:, None], d, e)


@dataclass
class BoxRows:
    """What a box contributes whatever the slot (one row per box), section 10.2: the geometry at its centre
    x0 (R, 3), its half-widths (R, 3) and half-diagonal (R,), the complex element rows (10, R, L) of B's value,
    gradient and Hessian at x0 (f_l, d f_l / d x_i for i = x, y, z and d^2 f_l / d x_i d x_j for the pairs
    HESSIAN_PAIRS: B0, grad B and Hess B of a slot are these rows times its weights), the distance of the box
    to the array centre (R,), and the element sums of the jets and of B's third-order remainder (6, R) (unit
    weights; a slot's sums are at most these times its largest |w_l|)."""

    x0: np.ndarray
    half: np.ndarray
    radius: np.ndarray
    geometry: ElementGeometry
    rows: np.ndarray
    d_c_box: np.ndarray
    sums: np.ndarray

    def take(self, idx: np.ndarray) -> "BoxRows":
        """The rows of the boxes idx (their order)."""
        g = self.geometry
        return BoxRows(self.x0[idx], self.half[idx], self.radius[idx],
                       ElementGeometry(g.d_c[idx], g.u_c[idx], g.d[idx], g.e[idx]), self.rows[:, idx],
                       self.d_c_box[idx], self.sums[:, idx])


HESSIAN_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))   # rows 4..9 of BoxRows.rows
# BoxRows.sums per unit weight: sum 1 / max(d_l,B, floor_l), V_B .. D3_B, and the third-order remainder of B (10.2)
(_ADM, _V, _D1, _D2, _D3, _R3) = range(6)


def _times(e: np.ndarray, re: np.ndarray, im: np.ndarray, out: np.ndarray) -> None:
    """out = e (re + j im), e complex and re, im real arrays of one shape."""
    np.multiply(e.real, re, out=out.real)
    out.real -= e.imag * im
    np.multiply(e.real, im, out=out.imag)
    out.imag += e.imag * re


BOX_BLOCK = 128                  # boxes whose element rows are formed at once (their temporaries stay in the cache)


def box_rows(model: ExactGain, lo_m: np.ndarray, hi_m: np.ndarray) -> BoxRows:
    """:class:`BoxRows` of the boxes [lo, hi] (R, 3), BOX_BLOCK boxes at a time (:func:`_block_rows`)."""
    rows = np.empty((10, len(lo_m), model.n_elements), dtype=complex)
    parts = [_block_rows(model, lo_m[a:a + BOX_BLOCK], hi_m[a:a + BOX_BLOCK], rows[:, a:a + BOX_BLOCK])
             for a in range(0, max(len(lo_m), 1), BOX_BLOCK)]
    if len(parts) == 1:
        return parts[0]
    def joined(get, axis=0):
        return np.concatenate([get(p) for p in parts], axis=axis)

    geo = ElementGeometry(joined(lambda p: p.geometry.d_c), joined(lambda p: p.geometry.u_c),
                          joined(lambda p: p.geometry.d), rows[0])
    return BoxRows(joined(lambda p: p.x0), joined(lambda p: p.half), joined(lambda p: p.radius), geo, rows,
                   joined(lambda p: p.d_c_box), joined(lambda p: p.sums, axis=1))


def _block_rows(model: ExactGain, lo_m: np.ndarray, hi_m: np.ndarray, rows: np.ndarray) -> BoxRows:
    """:class:`BoxRows` of the boxes [lo, hi] (R, 3), its element rows written into rows (10, R, L).

    With f_l = e^{j sigma kappa delta_l} / d_l, u_l the unit vector from p_l, v_l = u_l - u_c = -(delta_l u_c + o_l)
    / d_l: grad f_l = f_l (j sigma kappa v_l - u_l / d_l) and Hess f_l = f_l [-kappa^2 v_l v_l^T - (j sigma kappa
    / d_l) (v_l u_l^T + u_l v_l^T) + (3 / d_l^2 - j sigma kappa / d_l) u_l u_l^T + (j sigma kappa / d_c) u_c u_c^T
    + (j sigma kappa (1 / d_l - 1 / d_c) - 1 / d_l^2) I] (docs/certified_worst_case.md, section 10.2)."""
    kappa, sk = model.wavenumber_rad_per_m, model.sign * model.wavenumber_rad_per_m
    x0 = 0.5 * (lo_m + hi_m)
    half = 0.5 * (hi_m - lo_m)
    radius = np.sqrt(np.einsum("pk,pk->p", half, half))
    n_box, n_el = len(x0), model.n_elements
    geo = element_geometry(model, x0, out=rows[0])
    e = rows[0]
    y = x0 - model.centre_m
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_d = 1.0 / geo.d
        inv_c = (1.0 / geo.d_c)[:, None]
        delta = geo.d - geo.d_c[:, None]
        u = np.empty((3, n_box, n_el))
        v = np.empty((3, n_box, n_el))
        for i in range(3):
            u[i] = (y[:, i, None] - model.offsets_m[None, :, i]) * inv_d
            v[i] = -(delta * geo.u_c[:, i, None] + model.offsets_m[None, :, i]) * inv_d
            _times(e, -u[i] * inv_d, sk * v[i], rows[1 + i])
        inv2 = inv_d * inv_d
        diag_re, diag_im = -inv2, sk * (inv_d - inv_c)
        for k, (i, j) in enumerate(HESSIAN_PAIRS):
            uu = u[i] * u[j]
            re = (3.0 * inv2) * uu - kappa**2 * (v[i] * v[j])
            im = (geo.u_c[:, i, None] * geo.u_c[:, j, None]) * inv_c - (v[i] * u[j] + u[i] * v[j] + uu) * inv_d
            im *= sk
            if i == j:
                re += diag_re
                im += diag_im
            _times(e, re, im, rows[4 + k])
    # element distances over the box (d_l(x0) - R, and the admissible floor) and the jets' element sums
    d_c_box = box_nearest_m(model.centre_m, lo_m, hi_m)
    d_box = np.maximum(geo.d - radius[:, None], 0.0)
    mx, eps = phase_derivative_bounds(model, x0, radius, geo, d_box, d_c_box)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / d_box
        k2, ke = kappa * kappa, kappa * eps
        d1 = inv * (ke + inv)
        d2 = inv * (ke * ke + kappa * mx + 2.0 * ke * inv + 2.0 * inv * inv)
        third = (2.0 / SQRT3) * (inv * inv + 1.0 / d_c_box[:, None] ** 2)                 # >= |delta_l'''|
        d3 = inv * (ke * ke * ke + 3.0 * k2 * eps * mx + kappa * third + 3.0 * ke * ke * inv + 3.0 * kappa * mx * inv
                    + 6.0 * ke * inv * inv + 6.0 * inv * inv * inv)                        # (x * x * x: no pow)
        # the third-order remainder over the box: |grad delta_l . Delta| <= rho_l (box-aligned, section 10.2)
        r_ = radius[:, None]
        rnd = EPS_ROUNDING * model.offset_norm_m / geo.d * half.sum(axis=1)[:, None]
        rho = np.minimum(eps * r_, sum(np.abs(v[i]) * half[:, i, None] for i in range(3)) + rnd + mx * r_ * r_)
        kr, km = kappa * rho, kappa * mx * r_ * r_
        ir = inv * r_
        t3 = (inv * (kr * kr * kr + 3.0 * kr * km + kappa * third * r_**3) + 3.0 * inv * ir * (kr * kr + km)
              + 6.0 * kr * ir * ir * inv + 6.0 * ir * ir * ir * inv)
        sums = np.stack([(1.0 / np.maximum(d_box, model.element_floor_m)).sum(axis=1), inv.sum(axis=1),
                         d1.sum(axis=1), d2.sum(axis=1), d3.sum(axis=1), t3.sum(axis=1) / 6.0])  # (6, R)
    return BoxRows(x0, half, radius, geo, rows, d_c_box, np.where(np.isnan(sums), np.inf, sums))


def phase_derivative_bounds(model: ExactGain, x0: np.ndarray, radius: np.ndarray, geo: ElementGeometry,
                            d_box: np.ndarray, d_c_box: np.ndarray):
    """Bounds over each box (centre x0 (R, 3), half-diagonal radius (R,)) on the derivatives of every element's
    phase difference delta_l = d_l - d_c (section 10.1), (R, L) each:

    m_l >= sup |t^T (H_l - H_c) t| = sup |delta_l''| (|t| = 1): the smaller of 1 / min(d_l,B, d_c,B) (two PSD
    Hessians) and (2 / sqrt 3) |o_l| / (min(d_l,B, d_c,B)^2 - |o_l|^2 / 4) (the third derivative of a distance
    along the segment from p_c to p_l);
    eps_l >= sup |u_l - u_c| >= sup |delta_l'|: the smaller of |o_l| / sqrt(d_l,B d_c,B) (G2) and its value at
    x0 plus m_l R (the Jacobian of u_l - u_c is H_l - H_c), from |u_l - u_c| d_l d_c = |delta_l y + d_c o_l|
    (y = x0 - p_c), with EPS_ROUNDING |o_l| / d_l for its rounding.

    geo: the element geometry at x0; d_box (R, L), d_c_box (R,): lower bounds on d_l and d_c over the box."""
    o_norm = model.offset_norm_m
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        near = np.minimum(d_box, d_c_box[:, None])
        seg2 = near * near - 0.25 * o_norm**2
        m = np.minimum(1.0 / near, np.where(seg2 > 0.0, (2.0 / SQRT3) * o_norm / seg2, np.inf))
        d_c0 = geo.d_c[:, None]
        delta = geo.d - d_c0
        y_o = (x0 - model.centre_m) @ model.offsets_m.T
        w2 = (d_c0 * delta) ** 2 + 2.0 * delta * d_c0 * y_o + (o_norm * d_c0) ** 2
        eps0 = np.sqrt(np.maximum(w2, 0.0)) / (geo.d * d_c0) + EPS_ROUNDING * o_norm / geo.d
        eps = np.fmin(o_norm / np.sqrt(d_box * d_c_box[:, None]), eps0 + m * radius[:, None])
    return m, np.where(np.isnan(eps), np.inf, eps)


DENSE_FRACTION = 0.2     # a box with this share of the slots active takes one product over all of them


def _centre_sums(model: ExactGain, rows: np.ndarray, slot: np.ndarray, box: np.ndarray, tiled: bool = False):
    """B0, grad B and Hess B at the box centres for the pairs (slot (P,), box (P,), sorted by slot): the rows
    (10, R, L) of :class:`BoxRows` times the slots' weights, (10, P) complex. tiled: the pairs are every
    (box, slot) in box-major order, one matrix product over them all; else the boxes active for at least
    DENSE_FRACTION of the slots take one product over every slot (the pairs picked from it), the other pairs one
    product per slot over its boxes' rows (gathered)."""
    n, n_box, n_el = model.weights.shape[0], rows.shape[1], rows.shape[2]
    if tiled:
        return (rows.reshape(-1, n_el) @ model.weight_columns).reshape(len(rows), -1)
    out = np.empty((len(rows), len(slot)), dtype=complex)
    dense = np.bincount(box, minlength=n_box) >= DENSE_FRACTION * n
    picked = dense[box]
    if np.any(dense):
        idx = np.flatnonzero(dense)
        r = rows if len(idx) == n_box else rows[:, idx]
        full = (r.reshape(-1, n_el) @ model.weight_columns).reshape(len(rows), len(idx), n)
        where = np.cumsum(dense) - 1
        out[:, picked] = full[:, where[box[picked]], slot[picked]]
    rest = np.flatnonzero(~picked)
    if len(rest):
        s_rest = slot[rest]
        cut = np.flatnonzero(np.r_[True, s_rest[1:] != s_rest[:-1], True])
        for a, b in zip(cut[:-1], cut[1:]):
            out[:, rest[a:b]] = rows[:, box[rest[a:b]]] @ model.weights[s_rest[a]]
    return out


def _gain_at_rows(model: ExactGain, slot: np.ndarray, row: np.ndarray, x_m: np.ndarray) -> np.ndarray:
    """g_slot[p] at the points x_m[row[p]] (R, 3): the element geometry once per point, (P,)."""
    geo = element_geometry(model, x_m)
    u_mu, d_mu = unit_and_distance(x_m[row], model.uav_m[slot])
    b0 = np.einsum("pl,pl->p", np.take(model.weights, slot, axis=0), geo.e[row])
    e0 = np.exp(1j * model.wavenumber_rad_per_m * (d_mu + model.sign * geo.d_c[row]))
    h = model.sqrt_rho / d_mu + e0 * b0
    return h.real**2 + h.imag**2


def exact_box_bounds(model: ExactGain, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray,
                     slots_tiled: bool = False) -> BoxBounds:
    """Certified bounds on g_slot(x) over each box [lo, hi] (slot (P,) int, lo_m/hi_m (P, 3)), and an incumbent.

    Each distinct box's element geometry is computed once (slots_tiled: the pairs are box-major blocks holding
    every slot once, slot = tile(arange(N), B)); ub = min(envelope bound, second-order Taylor bound),
    docs/certified_worst_case.md, section 10.
    """
    if slots_tiled:
        n = len(model.weights)
        return model.tiled_bounds(lo_m[::n], hi_m[::n])[0]
    _, first, box = np.unique(np.concatenate([lo_m, hi_m], axis=1), axis=0, return_index=True, return_inverse=True)
    box = box.ravel()
    lo_r, hi_r = lo_m[first], hi_m[first]
    order = np.lexsort((box, slot))
    bb = pair_bounds(model, slot[order], box[order], lo_r, hi_r)
    back = np.empty_like(order)
    back[order] = np.arange(len(order))
    return BoxBounds(*(getattr(bb, f.name)[back] for f in fields(BoxBounds)))


EPS_ROUNDING = 1e-7             # relative rounding of |u_l - u_c| at a box centre (of |o_l| / d_l; section 10.1)
PAIR_SLICE = 2**13               # pairs whose per-pair arrays are formed at once (they then stay in the cache)


def pair_bounds(model: ExactGain, slot: np.ndarray, box: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray,
                tiled: bool = False, rows: BoxRows | None = None) -> BoxBounds:
    """The bounds of the pairs (slot[p], box[p]) over the boxes [lo, hi] (R, 3): sorted by slot, or (tiled)
    every (box, slot) in box-major order. The boxes' rows (rows, if already formed) and the pairs' sums at the
    centres are formed once, the per-pair bounds in slices of PAIR_SLICE pairs."""
    br = box_rows(model, lo_m, hi_m) if rows is None else rows
    centre = _centre_sums(model, br.rows, slot, box, tiled)
    parts = [_slice_bounds(model, br, slot[a:a + PAIR_SLICE], box[a:a + PAIR_SLICE], lo_m, hi_m,
                           centre[:, a:a + PAIR_SLICE])
             for a in range(0, len(slot), PAIR_SLICE)]
    if parts:
        ub, ub_env, ub_taylor, g_centre, grad_g, hess_g = (np.concatenate(c) for c in zip(*parts))
    else:
        ub, ub_env, ub_taylor, g_centre, hess_g, grad_g = (np.zeros(0),) * 5 + (np.zeros((0, 3)),)

    # incumbent: the centre where it lies in the region, else its projection onto it (geometry once per box)
    point_r, ok_r = project_admissible(model.region, br.x0)
    point, ok = point_r[box], ok_r[box]
    g_point = np.where(ok, g_centre, -np.inf)
    moved = ok_r & np.any(point_r != br.x0, axis=1)
    sel = np.nonzero(moved[box])[0]
    if len(sel):
        rows_moved = np.flatnonzero(moved)
        where = np.empty(len(moved), dtype=np.int64)
        where[rows_moved] = np.arange(len(rows_moved))
        g_point[sel] = _gain_at_rows(model, slot[sel], where[box[sel]], point_r[rows_moved])
    return BoxBounds(ub, ub_env, ub_taylor, g_centre, grad_g, hess_g, g_point, point)


def _slice_bounds(model: ExactGain, br: BoxRows, slot, box, lo_m, hi_m, centre):
    """The bounds of one slice of pairs: (ub, ub_envelope, ub_taylor, g_centre, grad_g, hess_g); centre (10, P)
    holds B0, grad B and Hess B at the pairs' box centres (:func:`_centre_sums`)."""
    sr, kappa, sigma = model.sqrt_rho, model.wavenumber_rad_per_m, model.sign
    x0, half, radius = br.x0[box], br.half[box], br.radius[box]
    r2 = radius * radius
    q = model.uav_m[slot]
    lo_p, hi_p = lo_m[box], hi_m[box]

    # the direct path
    u_mu, d_mu = unit_and_distance(x0, q)
    d_mu_box = box_nearest_m(q, lo_p, hi_p)
    a_max = sr / np.maximum(np.maximum(d_mu_box, model.uav_hemisphere_near_m[slot]), 1e-300)
    a_min = sr / np.minimum(box_farthest_m(q, lo_p, hi_p), model.uav_hemisphere_far_m[slot])
    a0 = sr / d_mu
    grad_a = -sr * u_mu / d_mu[:, None] ** 2
    jet_a = inverse_distance_jet(sr, d_mu_box)

    # B, its gradient and its Hessian at x0 (section 10.2)
    d_c, u_c = br.geometry.d_c[box], br.geometry.u_c[box]
    b0, grad_b = centre[0], centre[1:4].T
    hess_b_norm, hess_b_box = _hessian_norms(centre[4:], half)

    # the jets of B over the box: element sums times the slot's largest |w_l| (section 10.2)
    sums = br.sums[:, box] * model.weight_max[slot]
    d_c_box = br.d_c_box[box]
    grad_abs = np.abs(grad_b)
    grad_b_norm = np.sqrt(np.einsum("pk,pk->p", grad_abs, grad_abs))
    b0_abs = np.abs(b0)
    with np.errstate(divide="ignore", invalid="ignore"):
        jb3 = np.where(np.isfinite(sums[_D3]), sums[_D3], np.inf)
        jb2 = np.where(np.isfinite(sums[_D2]), np.minimum(sums[_D2], hess_b_norm + jb3 * radius), np.inf)
        jb1 = np.minimum(sums[_D1], grad_b_norm + hess_b_norm * radius + 0.5 * jb3 * r2)
        jb1 = np.where(np.isfinite(jb1), jb1, np.inf)
        # |B(x) - B(x0)| on the box: third-order Taylor with the exact gradient and Hessian at x0
        lin_b = np.einsum("pk,pk->p", grad_abs, half)                                     # max |grad B . Delta|
        dev_b = lin_b + 0.5 * np.minimum(hess_b_norm * r2, hess_b_box) + sums[_R3]
        dev_b = np.where(np.isfinite(dev_b), dev_b, np.inf)
        jb0 = np.minimum(sums[_V], b0_abs + dev_b)
    jet_b = Jet(jb0, jb1, jb2)

    # envelope bound over the admissible points: |B| <= F, Re(E B) <= |B0| cos(range) + dev_b (section 10.3)
    f_max = np.minimum(sums[_ADM], b0_abs + dev_b)
    grad_s = u_mu + sigma * u_c
    lin = np.einsum("pk,pk->p", np.abs(grad_s), half)
    with np.errstate(divide="ignore", invalid="ignore"):
        rem_mu, rem_c = 0.5 * r2 / d_mu_box, 0.5 * r2 / d_c_box
        dev_hi = lin + rem_mu + (rem_c if sigma > 0 else 0.0)
        dev_lo = -lin - (rem_c if sigma < 0 else 0.0)
    smooth = (d_c_box > 0.0) & (d_mu_box > 0.0)
    path = d_mu + sigma * d_c
    psi = kappa * path + np.angle(b0)
    dev_hi, dev_lo = np.where(smooth, dev_hi, 0.0), np.where(smooth, dev_lo, 0.0)
    cos_max = np.where(smooth, max_cos(psi + kappa * dev_lo, psi + kappa * dev_hi), 1.0)
    cross = np.minimum(b0_abs * cos_max + dev_b, f_max)
    a_ext = np.where(cross >= 0.0, a_max, a_min)
    ub_env = a_max * a_max + f_max * f_max + 2.0 * a_ext * cross
    scale = (a_max + f_max) ** 2

    # exact gradient at x0 of g = |a + E B|^2 (section 10.4)
    e0 = np.exp(1j * kappa * path)
    h0 = a0 + e0 * b0
    grad_h = grad_a + e0[:, None] * (1j * kappa * b0[:, None] * grad_s + grad_b)
    g_centre = h0.real**2 + h0.imag**2
    grad_g = 2.0 * np.real(np.conj(h0)[:, None] * grad_h)

    # jets over the whole box: E = e^{j kappa s}, |s'| <= S1, |s''| <= S2
    du_mu = unit_deviation(radius, d_mu_box, d_mu)
    du_c = unit_deviation(radius, d_c_box, d_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        s1_bound = np.minimum(2.0, np.linalg.norm(grad_s, axis=-1) + du_mu + du_c)
        s2_bound = 1.0 / d_mu_box + 1.0 / d_c_box
        jet_e = Jet(np.ones_like(s1_bound), kappa * s1_bound, kappa**2 * s1_bound**2 + kappa * s2_bound)
        jet_cross = jet_a * jet_e * jet_b
        jet_g = jet_a * jet_a + jet_b * jet_b + jet_cross + jet_cross
        hess_g = np.where(np.isfinite(jet_g.d2), jet_g.d2, np.inf)
        ub_taylor = g_centre + np.einsum("pk,pk->p", np.abs(grad_g), half) + 0.5 * hess_g * r2
    ub_taylor = np.where(np.isfinite(ub_taylor), ub_taylor, np.inf)
    ub = np.minimum(ub_env, ub_taylor) + ROUNDING_ALLOWANCE * scale

    return ub, ub_env, ub_taylor, g_centre, grad_g, hess_g


def _hessian_norms(hess: np.ndarray, half: np.ndarray):
    """Two bounds on |Delta^T H Delta| from the entries (6, P) of symmetric Hessians H (HESSIAN_PAIRS): (|H|_F (P,),
    sum_ij |H_ij| w_i w_j (P,)), w the box's half-widths (P, 3): the first bounds it per |Delta|^2, the second
    over the box."""
    frob2 = np.zeros(hess.shape[1])
    boxed = np.zeros(hess.shape[1])
    for h, (i, j) in zip(hess, HESSIAN_PAIRS):
        mag = np.abs(h)
        twice = 1.0 if i == j else 2.0
        frob2 += twice * mag * mag
        boxed += twice * mag * half[:, i] * half[:, j]
    return np.sqrt(frob2), boxed
