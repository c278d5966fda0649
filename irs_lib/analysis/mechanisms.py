"""Why a claim fails where it fails: short explanations computed from quantities the pipeline has.

Nothing is typed by hand: every sentence is assembled from numbers computed here from the points'
systems and trajectories and from the claims map (:mod:`irs_lib.analysis.claims_map`). The
quantities (docs/model.md for the channel model):

- **The jamming-noise crossover.** The direct jamming received at the UAV position q is
  p_m rho / d_mu(q)^2 (eq. 6, d_mu the distance to the jammer's nominal centre); it equals the
  noise power sigma^2 at p_m*(q) = sigma^2 d_mu(q)^2 / rho (:func:`jamming_noise_crossover_dbm`).
  Below p_m* the link is noise-limited (the jammer hardly matters), above it jamming-limited.
- **The hover point** of a trajectory (:func:`hover_point`): where the UAV spends the most slots,
  the mean of the largest set of slot positions within HOVER_RADIUS_M of one of them.
- **The direct link's best hover when jamming dominates.** Without an IRS the SINR of eq. (11) is
  (p rho / d_gu^2) / (p_m rho / d_mu^2 + sigma^2) -> (p / p_m) (d_mu / d_gu)^2 when
  p_m rho / d_mu^2 >> sigma^2, so the best hover maximises d_mu / d_gu over the plane z = H_u
  (:func:`direct_hover_optimum`, on a grid); in the noise-limited limit it is the point above the GN.
- **Reflected-to-direct amplitude ratios** (:func:`amplitude_ratio`). In the far-field model every
  element of the cascade of transmitter x has the amplitude |h_xr,l| |h_ru,l| = rho / (d_xr d_ru)
  (eq. 7), so the reflected amplitude is at most L rho / (d_xr d_ru) (all L terms co-phased),
  against the direct |h_xu| = sqrt(rho) / d_xu (eq. 6):

      a_x(q) = L sqrt(rho) d_xu / (d_xr d_ru).

  For the GN link (x = g) the phases can raise the received amplitude by at most the factor
  1 + a_g: a signal gain of at most 20 log10(1 + a_g) dB. For a jammer at a known position (x = m at
  the centre) they can lower its amplitude to no less than |1 - a_m| of the direct one: a
  suppression of at most 20 log10(1 / (1 - a_m)) dB when a_m < 1, complete nulling possible from
  a_m >= 1, i.e. from L* = d_mr d_ru / (sqrt(rho) d_mu) elements. For an unknown jammer the
  reflected jamming can add up to the factor 1 + a_m,worst, with d_mr the closest admissible
  jammer-IRS distance and d_mu the UAV's distance to the uncertainty region (the evaluator's
  certified bound, :func:`irs_lib.evaluation.evaluate.jamming_gain_upper_bound`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import AT_TOP, CLAIM_BY_ID, CROSSOVER, fig2_stats
from irs_lib.analysis.claims_map import point_verdicts
from irs_lib.analysis.vocabulary import (
    AXIS_SYMBOL,
    D_KNOWN,
    D_ROBUST,
    HOVER_RADIUS_M,
    HOVER_SHARE,
    L_AXIS,
    NAMES,
    PM_AXIS,
    G,
    M,
    W,
    is_holding,
)
from irs_lib.core.geometry import distance_m
from irs_lib.core.units import w_to_dbm
from irs_lib.io.results import read_point, read_summary
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System

GRID_STEP_M = 1.0          # resolution of the direct-hover grid


# -- the quantities -------------------------------------------------------------------------------
def above_gn_m(system: System) -> np.ndarray:
    """The point above the GN at the UAV height, (3,) metres: the noise-limited hover of the direct link."""
    return np.array([system.gn_m[0], system.gn_m[1], system.uav_height_m])


def jamming_noise_crossover_dbm(system: System, uav_m) -> np.ndarray:
    """p_m*(q) = sigma^2 d_mu(q)^2 / rho in dBm: the jammer power whose direct jamming at the UAV
    position q (..., 3) equals the noise power (d_mu to the jammer's nominal centre). (...,) dBm."""
    d = distance_m(uav_m, system.jammer_center_m)
    return w_to_dbm(system.noise_w * d**2 / system.rho)


def jamming_to_noise_db(system: System, uav_m, jammer_power_dbm) -> np.ndarray:
    """p_m rho / (d_mu^2 sigma^2) in dB at the UAV position(s): above 0 dB the link is jamming-limited."""
    return np.asarray(jammer_power_dbm, dtype=float) - jamming_noise_crossover_dbm(system, uav_m)


def hover_point(q_m: np.ndarray, radius_m: float = HOVER_RADIUS_M) -> tuple[np.ndarray, float]:
    """Where a trajectory (N+1, 3) hovers: (the mean (3,) of the largest set of slot positions q[1..N]
    within radius_m (horizontally) of one slot position, the share of slots in that set)."""
    slots = np.asarray(q_m, dtype=float)[1:]
    d = np.linalg.norm(slots[:, None, :2] - slots[None, :, :2], axis=-1)          # (N, N)
    near = d <= radius_m
    best = int(np.argmax(near.sum(axis=1)))
    return slots[near[best]].mean(axis=0), float(near[best].mean())


def max_share_near_gn(system: System, radius_m: float = HOVER_RADIUS_M) -> float:
    """The largest share of the slots q[1..N] that any feasible trajectory can place within radius_m
    (horizontally) of the GN: slot n can be there only if n D_max >= d_1 - r and
    (N - n) D_max >= d_2 - r (eq. 3-4), d_1, d_2 the horizontal distances from q0 and to qN."""
    g = system.gn_m[:2]
    d1 = max(float(np.linalg.norm(system.q_start_m[:2] - g)) - radius_m, 0.0)
    d2 = max(float(np.linalg.norm(system.q_end_m[:2] - g)) - radius_m, 0.0)
    n, dmax = system.n_slots, system.d_max_m
    first, last = max(math.ceil(d1 / dmax - 1e-12), 1), math.floor(n - d2 / dmax + 1e-12)
    return max(last - first + 1, 0) / n


def direct_hover_optimum(system: System, step_m: float = GRID_STEP_M) -> tuple[np.ndarray, float]:
    """The point at the UAV height maximising d_mu / d_gu (the direct link's SINR-optimal hover in the
    jamming-limited limit), on a grid of step_m over the box spanned by q0, qN, the GN and the
    jammer's centre, widened by H_u on every side. Returns (point (3,) metres, the ratio there)."""
    nodes = np.stack([system.q_start_m, system.q_end_m, system.gn_m, system.jammer_center_m])[:, :2]
    lo, hi = nodes.min(axis=0) - system.uav_height_m, nodes.max(axis=0) + system.uav_height_m
    xs, ys = np.arange(lo[0], hi[0] + step_m / 2, step_m), np.arange(lo[1], hi[1] + step_m / 2, step_m)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    pts = np.column_stack([grid, np.full(len(grid), system.uav_height_m)])
    ratio = distance_m(pts, system.jammer_center_m) / distance_m(pts, system.gn_m)
    i = int(np.argmax(ratio))
    return pts[i], float(ratio[i])


def direct_sinr_ratio(system: System, uav_m) -> np.ndarray:
    """d_mu / d_gu at the UAV position(s): the jamming-limited direct-link SINR is (p / p_m) times its square."""
    return distance_m(uav_m, system.jammer_center_m) / distance_m(uav_m, system.gn_m)


def amplitude_ratio(system: System, uav_m, tx_m, n_elements: int | None = None, d_xr_m=None, d_xu_m=None) -> np.ndarray:
    """a_x = L sqrt(rho) d_xu / (d_xr d_ru): the far-field model's largest reflected amplitude of
    transmitter x at the UAV over its direct amplitude (see the module docstring).

    uav_m (..., 3), tx_m (3,); n_elements: L (default the system's); d_xr_m, d_xu_m: distances to use
    instead of the transmitter's (e.g. the closest admissible ones for the worst case). (...,).
    """
    L = system.n_elements if n_elements is None else n_elements
    if system.irs_m is None or L == 0:
        return np.zeros(np.shape(uav_m)[:-1])
    d_xr = distance_m(tx_m, system.irs_m) if d_xr_m is None else d_xr_m
    d_xu = distance_m(uav_m, tx_m) if d_xu_m is None else d_xu_m
    return L * np.sqrt(system.rho) * d_xu / (d_xr * distance_m(uav_m, system.irs_m))


def gain_db(ratio: float) -> float:
    """20 log10(1 + a): the largest change of a received amplitude by co-phased reflections, dB."""
    return float(20.0 * np.log10(1.0 + ratio))


def suppression_db(ratio: float) -> float:
    """20 log10(1 / (1 - a)) for a < 1 (inf from a >= 1): the deepest cut of a known jammer, dB."""
    return math.inf if ratio >= 1.0 else float(-20.0 * np.log10(1.0 - ratio))


@dataclass(frozen=True)
class Deployment:
    """The amplitude ratios of one IRS deployment at a UAV position (``at_m``), for L elements.

    gn: a_g; jammer: a_m with the jammer at its centre; jammer_worst: a_m at the closest admissible
    jammer-IRS distance and the UAV's closest distance to the uncertainty region (D_m > 0);
    nulling_elements: L* = L / a_m, the L from which a known jammer can be nulled completely.
    """

    label: str
    irs_m: np.ndarray
    n_elements: int
    at_m: np.ndarray
    gn: float
    jammer: float
    jammer_worst: float

    @property
    def nulling_elements(self) -> float:
        return self.n_elements / self.jammer if self.jammer > 0 else math.inf

    def with_elements(self, n_elements: int) -> "Deployment":
        """The same deployment with L elements (every ratio is proportional to L)."""
        f = n_elements / self.n_elements
        return replace(self, n_elements=n_elements, gn=self.gn * f, jammer=self.jammer * f,
                       jammer_worst=self.jammer_worst * f)


def deployment(label: str, system: System, at_m=None) -> Deployment:
    """The ratios of the system's IRS at the UAV position ``at_m`` (default: above the GN)."""
    q = above_gn_m(system) if at_m is None else np.asarray(at_m, dtype=float)
    region = JammerRegion.from_system(system)
    worst = amplitude_ratio(system, q, system.jammer_center_m, d_xr_m=region.closest_irs_distance_m(),
                            d_xu_m=max(float(region.closest_distance_m(q)), 1e-12))
    return Deployment(label, np.asarray(system.irs_m, dtype=float), system.n_elements, q,
                      float(amplitude_ratio(system, q, system.gn_m)),
                      float(amplitude_ratio(system, q, system.jammer_center_m)),
                      float(worst))


@dataclass(frozen=True)
class MechanismContext:
    """What the explanations are built from.

    reference_m: (3,) the point above the GN at H_u; noise_dbm: sigma^2; crossover_dbm: p_m* there;
    direct_optimum_m: (3,) the maximiser of d_mu / d_gu at H_u and direct_optimum_gain_db, its
    jamming-limited direct-link SINR advantage over the reference point, 20 log10 of the ratio of
    d_mu / d_gu; deployments: label -> :class:`Deployment` (at the reference point; with D_m > 0 for
    the worst case); max_share_near_gn: :func:`max_share_near_gn`; hovers: one row per point with a
    trajectory: label, jammer_radius_m, jammer_power_dbm, hover_x_m, hover_y_m, hover_share,
    hover_crossover_dbm (p_m* at the hover point).
    """

    reference_m: np.ndarray
    noise_dbm: float
    crossover_dbm: float
    direct_optimum_m: np.ndarray
    direct_optimum_gain_db: float
    deployments: dict[str, Deployment]
    max_share_near_gn: float = 1.0
    hovers: pd.DataFrame = field(default_factory=pd.DataFrame)

    def hover(self, label: str, radius: float, pm: float) -> pd.Series | None:
        h = self.hovers
        if h.empty:
            return None
        rows = h[(h["label"] == label) & np.isclose(h["jammer_radius_m"], radius)
                 & np.isclose(h["jammer_power_dbm"], pm)]
        return rows.iloc[0] if len(rows) else None


def mechanism_context(systems: dict[str, System], trajectories: pd.DataFrame | None = None) -> MechanismContext:
    """The context from one system per scheme label (the geometry of a deployment; the system of
    the w/o IRS scheme, or any, gives the shared geometry) and the trajectories of a sweep's points
    (:func:`irs_lib.analysis.claims.fig2_stats`, optional)."""
    base = next(iter(systems.values()))
    ref = above_gn_m(base)
    opt, ratio = direct_hover_optimum(base)
    deps = {lbl: deployment(lbl, s, ref) for lbl, s in systems.items() if s.irs_m is not None}
    hovers = []
    if trajectories is not None:
        for _, r in trajectories.iterrows():
            point, share = hover_point(r["q"])
            hovers.append({"label": r["label"], "jammer_radius_m": float(r["jammer_radius_m"]),
                           "jammer_power_dbm": float(r["jammer_power_dbm"]), "hover_x_m": point[0],
                           "hover_y_m": point[1], "hover_share": share,
                           "hover_crossover_dbm": float(jamming_noise_crossover_dbm(base, point))})
    return MechanismContext(ref, float(w_to_dbm(base.noise_w)), float(jamming_noise_crossover_dbm(base, ref)), opt,
                            float(20.0 * np.log10(ratio / float(direct_sinr_ratio(base, ref)))), deps,
                            max_share_near_gn(base),
                            pd.DataFrame(hovers))


def context_from_results(results_dir: str | Path) -> MechanismContext:
    """:func:`mechanism_context` of results/fig3 (its points' systems, with D_m = 20 where the sweep has
    it, and trajectories)."""
    r = Path(results_dir)
    summary = read_summary(r / "fig3.csv")
    ok = summary[summary["status"] != "failed"].sort_values("jammer_radius_m", ascending=False)
    systems = {}
    for _, row in ok.drop_duplicates("label").iterrows():
        systems[row["label"]] = read_point(r / "fig3" / row["point"])[2]
    return mechanism_context(systems, fig2_stats(summary, r / "fig3"))


# -- sentences ------------------------------------------------------------------------------------
def _xy(p) -> str:
    return f"({p[0]:.0f}, {p[1]:.0f}) m"


def _values(xs, axis: str) -> str:
    sym, unit = AXIS_SYMBOL[axis]
    return f"{sym} = {', '.join(f'{x:g}' for x in xs)}{' ' + unit if unit else ''}"


def regime_sentence(fails_at: list[float], crossover_dbm: float) -> str:
    """Where the failing jammer powers lie with respect to p_m* (noise- or jamming-limited)."""
    above = [x for x in fails_at if x > crossover_dbm]
    below = [x for x in fails_at if x <= crossover_dbm]
    head = f"The direct jamming at the point above the GN equals the noise at p_m* = {crossover_dbm:.1f} dBm"
    if not below:
        return f"{head}; every failing p_m lies above it, where the link is jamming-limited."
    if not above:
        return f"{head}; every failing p_m lies below it, where the link is noise-limited and the jammer hardly counts."
    return (f"{head}; the claim fails on both sides of it ({_values(below, PM_AXIS)} noise-limited, "
            f"{_values(above, PM_AXIS)} jamming-limited).")


def deployment_sentence(dep: Deployment) -> str:
    """The deployment's amplitude ratios and what they allow, in dB."""
    sup = suppression_db(dep.jammer)
    sup_txt = "complete nulling of a known jammer" if math.isinf(sup) else f"a known jammer cut by at most {sup:.2f} dB"
    return (f"{NAMES.get(dep.label, dep.label)} (L = {dep.n_elements}, above the GN): reflected/direct amplitude a_g = "
            f"{dep.gn:.3g} for the GN (signal up by at most {gain_db(dep.gn):.2f} dB), a_m = {dep.jammer:.3g} for the "
            f"jammer at its centre ({sup_txt}; nulling needs L >= {dep.nulling_elements:.0f}), a_m = "
            f"{dep.jammer_worst:.3g} for the closest admissible jammer (jamming up by at most "
            f"{gain_db(dep.jammer_worst):.2f} dB)")


def hover_sentence(ctx: MechanismContext, label: str, radius: float, pms: list[float]) -> str:
    """Where the scheme hovers at the given p_m (consecutive p_m with hover points within
    HOVER_RADIUS_M / 2 of each other are one group), against the point above the GN and the direct
    optimum, with the received jamming against the noise there."""
    groups: list[list[tuple[float, np.ndarray, float, float]]] = []
    for pm in pms:
        h = ctx.hover(label, radius, pm)
        if h is None:
            continue
        p = np.array([h["hover_x_m"], h["hover_y_m"]])
        item = (pm, p, float(h["hover_share"]), pm - float(h["hover_crossover_dbm"]))
        if groups and np.linalg.norm(p - groups[-1][0][1]) <= HOVER_RADIUS_M / 2:
            groups[-1].append(item)
        else:
            groups.append([item])
    parts = []
    for g in groups:
        p = np.mean([it[1] for it in g], axis=0)
        share = np.mean([it[2] for it in g])
        jnr = [it[3] for it in g]
        at = f"{g[0][0]:g} dBm" if len(g) == 1 else f"{g[0][0]:g} to {g[-1][0]:g} dBm"
        jnr_txt = f"{jnr[0]:+.1f} dB" if len(g) == 1 else f"{min(jnr):+.1f} to {max(jnr):+.1f} dB"
        parts.append(f"at {at} near {_xy(p)} ({100 * share:.0f} % of the slots; "
                     f"{np.linalg.norm(p - ctx.reference_m[:2]):.0f} m from above the GN, "
                     f"{np.linalg.norm(p - ctx.direct_optimum_m[:2]):.0f} m from the direct optimum; jamming {jnr_txt} "
                     "against the noise there)")
    return f"{NAMES.get(label, label)} at D_m = {radius:g} m hovers " + "; ".join(parts) + "." if parts else ""


def direct_optimum_sentence(ctx: MechanismContext) -> str:
    return (f"The direct optimum {_xy(ctx.direct_optimum_m)} maximises d_mu / d_gu at H_u: when jamming dominates, the "
            f"direct link's SINR there is {ctx.direct_optimum_gain_db:.1f} dB above its value over the GN.")


def _pm_fails(fails: pd.DataFrame) -> list[float]:
    return sorted({float(x) for x in fails["regime_value"]})


def _explain_hover(labels, budget: bool = False):
    def explain(fails, ctx):
        pms = _pm_fails(fails)
        out = [regime_sentence(pms, ctx.crossover_dbm)]
        if budget:
            out.append(f"The flight leaves room for at most {100 * ctx.max_share_near_gn:.0f} % of the slots within "
                       f"{HOVER_RADIUS_M:g} m of the GN (the claim needs {100 * HOVER_SHARE:.0f} %).")
        for r in sorted({float(v) for v in fails["jammer_radius_m"].fillna(0.0)}):
            sel = fails[fails["jammer_radius_m"].fillna(0.0) == r]
            out += [s for s in (hover_sentence(ctx, lbl, r, _pm_fails(sel)) for lbl in labels) if s]
        out.append(direct_optimum_sentence(ctx))
        return " ".join(out)
    return explain


def _explain_2e(fails, ctx):
    pms = _pm_fails(fails)
    out = [regime_sentence(pms, ctx.crossover_dbm)]
    out += [s for s in (hover_sentence(ctx, lbl, r, pms) for r in (D_KNOWN, D_ROBUST) for lbl in (M, W)) if s]
    return " ".join(out + [direct_optimum_sentence(ctx)])


def _explain_irs_g_helps(fails, ctx):
    """2f, 3e, 4c: IRS-G's signal boost against the jamming the IRSs may add."""
    out = []
    if (fails["regime_axis"] == PM_AXIS).all():
        out.append(regime_sentence(_pm_fails(fails), ctx.crossover_dbm))
    for lbl in (G, M):
        if lbl in ctx.deployments:
            out.append(_scaled(ctx.deployments[lbl], fails).rstrip(".") + ".")
    g = ctx.deployments.get(G)
    if g is not None:
        out.append(f"IRS-G can help only as long as its signal gain of at most {gain_db(g.gn):.2f} dB outweighs what "
                   f"the uncertainty costs; its reflected jamming adds at most {gain_db(g.jammer_worst):.2f} dB.")
    return " ".join(out)


def _scaled(dep: Deployment, fails: pd.DataFrame) -> str:
    """The deployment sentence at the L of the failing points (the largest), on the L axis."""
    if (fails["regime_axis"] == L_AXIS).all():
        return deployment_sentence(dep.with_elements(int(max(fails["regime_value"])))) + "."
    return deployment_sentence(dep) + "."


def _explain_3a(fails, ctx):
    out = [regime_sentence(_pm_fails(fails), ctx.crossover_dbm)]
    out += [_scaled(ctx.deployments[lbl], fails) for lbl in (G, M) if lbl in ctx.deployments]
    out.append("In the noise-limited regime only the signal gain counts; in the jamming-limited one also the cut of "
               "the jamming, and both are small where a_g and a_m are.")
    return " ".join(out)


def _explain_3b(fails, ctx):
    g, m = ctx.deployments.get(G), ctx.deployments.get(M)
    out = [regime_sentence(_pm_fails(fails), ctx.crossover_dbm)]
    if g is not None and m is not None:
        lead = "IRS-G" if gain_db(g.gn) > gain_db(m.gn) else "IRS-M"
        out.append(f"Noise-limited, the larger signal gain leads: IRS-G at most {gain_db(g.gn):.2f} dB, IRS-M at most "
                   f"{gain_db(m.gn):.2f} dB ({lead} ahead). Jamming-limited, IRS-M can also cut the known jammer by up "
                   f"to {suppression_db(m.jammer):.2f} dB (IRS-G: {suppression_db(g.jammer):.2f} dB).")
    return " ".join(out)


def _explain_3c(fails, ctx):
    pms = _pm_fails(fails)
    return (regime_sentence(pms, ctx.crossover_dbm) + " The received jamming over the GN is "
            + ", ".join(f"{pm - ctx.crossover_dbm:+.1f} dB at {pm:g} dBm" for pm in pms) +
            " relative to the noise: where it is far below, the uncertainty of the jammer's position costs (almost) "
            "nothing and the rates at D_m = 0 and 20 m coincide to the evaluator's precision.")


def _explain_irs_m_below(fails, ctx):
    """3d, 4d: IRS-M below w/o IRS under uncertainty."""
    m = ctx.deployments.get(M)
    out = []
    if (fails["regime_axis"] == PM_AXIS).all():
        out.append(regime_sentence(_pm_fails(fails), ctx.crossover_dbm))
    if m is not None:
        if (fails["regime_axis"] == L_AXIS).all():
            m = m.with_elements(int(max(fails["regime_value"])))
        out.append(deployment_sentence(m) + ".")
        noise_limited = (fails["regime_axis"] == PM_AXIS).all() and max(fails["regime_value"]) <= ctx.crossover_dbm
        if noise_limited:
            out.append(f"There the extra jamming IRS-M may reflect (up to {gain_db(m.jammer_worst):.2f} dB) stays "
                       f"below the noise, while its signal gain (up to {gain_db(m.gn):.2f} dB) remains, so IRS-M is "
                       "not below w/o IRS.")
        else:
            out.append(f"IRS-M stays at or above w/o IRS where its signal gain (up to {gain_db(m.gn):.2f} dB) and its "
                       "cut of the jamming outweigh the extra jamming it may reflect (up to "
                       f"{gain_db(m.jammer_worst):.2f} dB).")
    return " ".join(out)


def _explain_l_growth(label):
    def explain(fails, ctx):
        dep = ctx.deployments.get(label)
        if dep is None:
            return ""
        ls = sorted({int(x) for x in fails["regime_value"]})
        rows = [f"L = {n}: a_g = {dep.with_elements(n).gn:.3g}, a_m = {dep.with_elements(n).jammer:.3g}" for n in ls]
        txt = (f"{NAMES[label]}'s amplitude ratios grow in proportion to L ({'; '.join(rows)}). "
               f"A known jammer can be nulled completely only from L* = {dep.nulling_elements:.0f} elements")
        if label == M:
            txt += (f", {'beyond' if dep.nulling_elements > max(ls) else 'within'} the largest L = {max(ls)} of the "
                    "sweep: below L* every added element deepens the cut of the jamming (20 log10 1/(1 - a_m) grows "
                    "faster than linearly in a_m), so the rate need not saturate.")
        else:
            txt += "; the signal gain 20 log10(1 + a_g) grows ever more slowly in L."
        return txt
    return explain


EXPLAINERS: dict[str, Callable[[pd.DataFrame, MechanismContext], str]] = {
    "2a": _explain_hover([G], budget=True), "2b": _explain_hover([M]), "2c": _explain_hover([G, M, W]),
    "2d": _explain_hover([G, M, W]), "2e": _explain_2e, "2f": _explain_irs_g_helps, "3a": _explain_3a,
    "3b": _explain_3b, "3c": _explain_3c, "3d": _explain_irs_m_below, "3e": _explain_irs_g_helps,
    "4a": _explain_l_growth(M), "4b": _explain_l_growth(G), "4c": _explain_irs_g_helps, "4d": _explain_irs_m_below,
}


def _failing(pts: pd.DataFrame, claim_id: str) -> pd.DataFrame:
    """The points of a claim where it does not hold (3b: where IRS-G leads at the top or trails at the
    bottom of the axis, i.e. where the crossover pattern is broken; 4a: the top L if it is not saturated)."""
    own = pts[pts["claim"] == claim_id].sort_values("regime_value")
    spec = CLAIM_BY_ID[claim_id]
    bad = ~own["verdict"].map(is_holding)
    if spec.pattern == CROSSOVER and len(own):
        lo, hi = own["regime_value"].min(), own["regime_value"].max()
        bad = (bad & (own["regime_value"] == lo)) | (~bad & (own["regime_value"] == hi))
    elif spec.pattern == AT_TOP and len(own):
        bad = bad & (own["regime_value"] == own["regime_value"].max())
    return own[bad & (own["verdict"] != "no data")]


def mechanisms(cmap: pd.DataFrame, ctx: MechanismContext) -> pd.DataFrame:
    """For each claim of the map that fails somewhere: claim, fails_at (its failing regime values),
    explanation (the sentence, from the numbers). Claims that hold everywhere are left out."""
    pts = point_verdicts(cmap)
    rows = []
    for cid in dict.fromkeys(pts["claim"]):
        fails = _failing(pts, cid)
        if fails.empty:
            continue
        axis = CLAIM_BY_ID[cid].axis
        text = f"{cid} fails at {_values(_pm_fails(fails), axis)}. " + EXPLAINERS[cid](fails, ctx)
        rows.append({"claim": cid, "fails_at": _pm_fails(fails), "explanation": text.strip()})
    return pd.DataFrame(rows, columns=["claim", "fails_at", "explanation"])
