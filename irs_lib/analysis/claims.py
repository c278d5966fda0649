"""The paper's claims (Section IV), each decided by numbers from the result files.

Each claim is defined once (:data:`CLAIMS`), as the comparisons it needs at one point of a sweep
(one p_m, one L): a list of :class:`Condition` (``lhs relation rhs``) built from a
:class:`SweepTable`. :func:`fig2_claims`, :func:`fig3_claims` and :func:`fig4_claims` decide a claim
over the paper's points; :mod:`irs_lib.analysis.claims_map` decides the same conditions at every
point of a sweep. :func:`phase_bits_claims` decides two claims that are not the paper's (it designs
continuous phases only) on the b-bit phases' sweep (``params/phase_bits.yaml``), with the same
conditions and verdicts; :func:`jammers_claims` two more on the K jammers' sweep (``params/jammers.yaml``).
Nothing here is typed by hand: change a result file and the verdict follows. The
rate used throughout is the evaluator's per-slot worst-case rate (with D_m = 0 it equals the rate at
the known position).

Verdicts (:data:`irs_lib.analysis.vocabulary.VERDICTS`), from the conditions of a claim:

- ``holds, certified``: every condition holds, and each rate comparison is decided by the
  evaluator's certified bracket: for ``A > B``, A's lower bound (``rate_*_lower_bound_bps_hz``)
  exceeds B's found value, so the true values are ordered whatever the worst-case search missed;
- ``holds within the bracket``: every condition holds on the found values, but for at least one
  comparison the brackets [lower bound, found] overlap;
- ``holds``: every condition holds and no bracket applies (trajectory descriptors are exact; a
  rate without a lower-bound column has no bracket);
- ``partly``: some conditions hold; ``does not hold``: none; ``no data``: no condition could be formed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.analysis.vocabulary import (
    AXIS_SYMBOL,
    BITS_AXIS,
    CLOSE_BITS,
    CLOSE_BITS_GAP_BPS_HZ,
    D_KNOWN,
    D_ROBUST,
    FAILS,
    HOLDS,
    HOLDS_BRACKET,
    HOLDS_CERTIFIED,
    HOVER_RADIUS_M,
    HOVER_SHARE,
    JAMMERS_AXIS,
    L_AXIS,
    METRIC,
    NAMES,
    NO_DATA,
    PARTLY,
    PM_AXIS,
    QG,
    QM,
    RATE_UNIT,
    SATURATION_SHARE,
    STRAIGHT_RATIO,
    G,
    M,
    W,
)
from irs_lib.io.results import lower_bound_column, read_point, read_summary

# how a claim's per-point conditions decide the claim over the whole axis
EVERYWHERE = "everywhere"    # at every point
CROSSOVER = "crossover"      # at the lowest point, and not at the highest (3b: a change of leader)
AT_TOP = "at the top"        # at the highest point (4a: "then saturates")


@dataclass(frozen=True)
class Quantity:
    """A number a claim compares: ``value`` (a rate found by the evaluator's worst-case search, a
    trajectory length, ...) and ``lower``, a certified lower bound of the true value (NaN: none);
    ``exact``: the value is exact (a descriptor of the design, not the result of a search);
    ``points``: the sweep points it is read from (their ``point`` names in the summary, the folders
    under the sweep's results directory; empty when the table has no ``point`` column)."""

    value: float
    lower: float = math.nan
    exact: bool = False
    points: tuple[str, ...] = ()


def exact(value: float, points: tuple[str, ...] = ()) -> Quantity:
    return Quantity(float(value), float(value), True, points)


def _union(*groups: tuple[str, ...]) -> tuple[str, ...]:
    """The point names of several groups, each once, in order of first appearance."""
    return tuple(dict.fromkeys(p for g in groups for p in g))


def point_names(*rows: pd.Series) -> tuple[str, ...]:
    """The ``point`` names of summary rows (those that have one)."""
    return _union(*(((str(r["point"]),) if "point" in r and not pd.isna(r["point"]) else ()) for r in rows))


def larger(*qs: Quantity) -> Quantity:
    """max of several quantities (the lower bound of a max is the max of the lower bounds)."""
    return Quantity(max(q.value for q in qs), max(q.lower for q in qs), all(q.exact for q in qs),
                    _union(*(q.points for q in qs)))


@dataclass(frozen=True)
class Condition:
    """One comparison ``lhs relation rhs`` a claim needs at one point.

    relation: ">", ">=", "<" or "<="; ``unit`` names the unit of both sides (bit/s/Hz, m, or "" for
    a share). A found worst-case rate is an upper bound on the true worst case, so each side's true
    value lies in [lower, value]: the comparison is *decided* when the brackets cannot overlap the
    wrong way, e.g. ``A > B`` with A.lower > B.value.
    """

    name: str
    lhs: Quantity
    relation: str
    rhs: Quantity
    unit: str = ""

    def _big_small(self) -> tuple[Quantity, Quantity, bool]:
        """(the side that must be larger, the other side, strict)."""
        if self.relation in (">", ">="):
            return self.lhs, self.rhs, self.relation == ">"
        return self.rhs, self.lhs, self.relation == "<"

    @property
    def holds(self) -> bool:
        big, small, strict = self._big_small()
        return bool(big.value > small.value) if strict else bool(big.value >= small.value)

    @property
    def margin(self) -> float:
        """Larger side minus smaller side as the claim needs them (positive when it holds), in ``unit``."""
        big, small, _ = self._big_small()
        return float(big.value - small.value)

    @property
    def decided(self) -> bool | None:
        """True when the outcome is certain (exact values, or the certified bounds exclude the other
        outcome), False when only the found values decide it, None when a side has no bound."""
        big, small, strict = self._big_small()
        if big.exact and small.exact:
            return True
        if any(not q.exact and math.isnan(q.lower) for q in (big, small)):
            return None
        if self.holds:
            return bool(big.lower > small.value) if strict else bool(big.lower >= small.value)
        return bool(small.lower >= big.value) if strict else bool(small.lower > big.value)

    @property
    def bracketed(self) -> bool:
        """Whether a certified bracket takes part (some side is a searched value with a lower bound)."""
        return any(not q.exact and not math.isnan(q.lower) for q in (self.lhs, self.rhs))

    @property
    def points(self) -> tuple[str, ...]:
        """The sweep points both sides are read from, each once."""
        return _union(self.lhs.points, self.rhs.points)

    def negated(self) -> "Condition":
        flip = {">": "<=", ">=": "<", "<": ">=", "<=": ">"}
        return Condition(f"not ({self.name})", self.lhs, flip[self.relation], self.rhs, self.unit)

    def describe(self) -> str:
        """``lhs vs rhs`` with the certified lower bounds where there are any."""
        def side(q: Quantity) -> str:
            s = _num(q.value, self.unit)
            return s if q.exact or math.isnan(q.lower) else f"{s} (>= {_num(q.lower, self.unit)})"
        return (f"{side(self.lhs)} {self.relation} {side(self.rhs)}" if self.holds
                else f"{side(self.lhs)} vs {side(self.rhs)}")


def _num(v: float, unit: str) -> str:
    if unit == "m":
        return f"{v:.1f}"
    return f"{v:.3f}" if unit == RATE_UNIT else f"{v:.2f}"


def verdict(conditions: list[Condition]) -> str:
    """The verdict of a claim from its conditions (see the module docstring)."""
    if not conditions:
        return NO_DATA
    flags = [c.holds for c in conditions]
    if not all(flags):
        return PARTLY if any(flags) else FAILS
    decided = [c.decided for c in conditions]
    if any(d is None for d in decided) or not any(c.bracketed for c in conditions):
        return HOLDS
    return HOLDS_CERTIFIED if all(decided) else HOLDS_BRACKET


def certified(conditions: list[Condition]) -> bool | None:
    """The "certified" marker of a verdict: True when every outcome is certain and a bracket takes
    part, False when some bracketed outcome rests on the found values only, None when no bracket
    applies (exact descriptors only, a missing bound, or no conditions)."""
    decided = [c.decided for c in conditions]
    if not conditions or any(d is None for d in decided) or not any(c.bracketed for c in conditions):
        return None
    return all(decided)


@dataclass(frozen=True)
class Tightest:
    """One condition of a claim at the axis value where its margin is smallest.

    x: that axis value (p_m in dBm or L); condition: the condition there (its ``margin`` in its
    ``unit``, its ``points`` the sweep points compared); n_points: at how many axis values the claim
    decides this condition.
    """

    x: float
    condition: Condition
    n_points: int


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: its id (2a ... 4d), figure, the paper's words, the numbers that decide it
    (as a sentence built from the results) and the verdict computed from them.

    As data: ``axis`` (the sweep axis column, "" when no point was read), ``radius_m`` (the D_m the
    claim is stated at; None where it compares D_m = 0 with D_m = 20) and ``points``: (x, conditions)
    at every axis value that decides the claim (its pattern applied: 3b's last point negated, 4a's
    last point only), in axis order.
    """

    claim_id: str
    figure: str
    text: str
    evidence: str
    verdict: str
    axis: str = ""
    radius_m: float | None = None
    points: tuple[tuple[float, tuple[Condition, ...]], ...] = ()

    @property
    def tightest(self) -> tuple[Tightest, ...]:
        """Per condition (by name, in the order they first appear) the point of its smallest margin."""
        best: dict[str, Tightest] = {}
        count: dict[str, int] = {}
        for x, conds in self.points:
            for c in conds:
                count[c.name] = count.get(c.name, 0) + 1
                if c.name not in best or c.margin < best[c.name].condition.margin:
                    best[c.name] = Tightest(x, c, 0)
        return tuple(Tightest(t.x, t.condition, count[name]) for name, t in best.items())

    @property
    def deciding(self) -> Tightest | None:
        """The condition that decides the verdict: the failing one with the most negative margin where
        some condition fails, else the one with the smallest margin (None without conditions). Margins
        are compared as numbers, also between units (claim 4a: a rate and a share)."""
        tight = self.tightest
        return min(tight, key=lambda t: (t.condition.holds, t.condition.margin)) if tight else None


# -- looking up the points of a sweep -------------------------------------------------------------
def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] != "failed"] if "status" in df else df


class SweepTable:
    """The points of a sweep, looked up by scheme label, D_m and the value of the sweep axis.

    df: one row per point (a sweep summary, or :func:`fig2_stats`'s table) with columns ``label``,
    ``jammer_radius_m``, the axis column and the metric; failed points (``status`` = failed) count
    as absent. axis: "jammer_power_dbm" (dBm) or "n_elements" (L).
    """

    def __init__(self, df: pd.DataFrame, axis: str, metric: str = METRIC):
        self.all_rows, self.rows, self.axis, self.metric = df, _ok(df), axis, metric

    def _select(self, rows: pd.DataFrame, label: str, radius: float) -> pd.DataFrame:
        return rows[(rows["label"] == label) & np.isclose(rows["jammer_radius_m"].astype(float), radius)]

    def row(self, label: str, radius: float, x: float | None = None) -> pd.Series | None:
        """The point of ``label`` at D_m = radius and axis value x; x None: the label's only point at
        that radius (the scheme without IRS on the L axis). None when there is no such point."""
        rows = self._select(self.rows, label, radius)
        if x is not None:
            rows = rows[np.isclose(rows[self.axis].astype(float), x)]
        return rows.iloc[0] if len(rows) == 1 else None

    def rate(self, label: str, radius: float, x: float | None = None) -> Quantity | None:
        """The metric of one point with its certified lower bound (NaN when the summary has none)."""
        r = self.row(label, radius, x)
        if r is None or pd.isna(r.get(self.metric)):
            return None
        lb = r.get(lower_bound_column(self.metric), math.nan)
        return Quantity(float(r[self.metric]), math.nan if pd.isna(lb) else float(lb), points=point_names(r))

    def axis_values(self, labels, radius: float | None = None) -> list[float]:
        """Sorted axis values of the points (failed ones included) of ``labels`` (at D_m = radius, or any)."""
        rows = self.all_rows[self.all_rows["label"].isin(labels)]
        if radius is not None:
            rows = rows[np.isclose(rows["jammer_radius_m"].astype(float), radius)]
        return sorted({float(v) for v in rows[self.axis]})

    def radii(self) -> list[float]:
        return sorted({float(v) for v in self.all_rows["jammer_radius_m"]})


# -- the claims, each defined once as its conditions at one point ---------------------------------
ConditionsFn = Callable[[SweepTable, float, "float | None"], "list[Condition] | None"]


@dataclass(frozen=True)
class ClaimSpec:
    """One claim: the paper's words and how to decide it at one point.

    axis: the sweep axis of its points; radius_m: the D_m the paper states it at (None: it compares
    D_m = 0 with D_m = 20); labels: the schemes whose points are its points on the axis;
    conditions(table, x, radius): its conditions at axis value x ([] when a point is missing, None
    where the claim is not defined, e.g. a step in L at the first L); pattern: how the per-point
    conditions decide the claim (EVERYWHERE, CROSSOVER, AT_TOP); at_point: what one point decides,
    where it differs from the claim's words; trajectory: whether it needs the points' trajectories.
    """

    claim_id: str
    figure: str
    text: str
    axis: str
    radius_m: float | None
    labels: tuple[str, ...]
    conditions: ConditionsFn
    pattern: str = EVERYWHERE
    at_point: str = ""
    trajectory: bool = False


def _rates(t: SweepTable, x, r, *labels):
    """The rates of several schemes at one point, None for each that is missing."""
    return [t.rate(lbl, r, x) for lbl in labels]


def _rate_gt(a: str, b: str) -> ConditionsFn:
    def conds(t, x, r):
        qa, qb = _rates(t, x, r, a, b)
        return [] if qa is None or qb is None else [Condition(f"{NAMES[a]} > {NAMES[b]}", qa, ">", qb, RATE_UNIT)]
    return conds


def _c2a(t, x, r):
    g = t.row(G, r, x)
    return [] if g is None else [Condition(f"IRS-G's share of slots within {HOVER_RADIUS_M:g} m of the GN >= "
                                           f"{HOVER_SHARE:g}", exact(g["hover_share"], point_names(g)), ">=",
                                           exact(HOVER_SHARE))]


def _c2b(t, x, r):
    m = t.row(M, r, x)
    return [] if m is None else [Condition(f"IRS-M's path / straight line <= {STRAIGHT_RATIO:g}",
                                           exact(m["path_length_m"] / m["straight_length_m"], point_names(m)), "<=",
                                           exact(STRAIGHT_RATIO))]


def _c2c(t, x, r):
    g, m, w = (t.row(lbl, r, x) for lbl in (G, M, W))
    if g is None or m is None or w is None:
        return []
    d = {lbl: exact(row["mean_jammer_distance_m"], point_names(row)) for lbl, row in ((G, g), (M, m), (W, w))}
    return [Condition("w/o IRS's mean distance to the jammer >= the IRS schemes' largest", d[W], ">=",
                      larger(d[G], d[M]), "m")]


def _c2d(t, x, r):
    g, m, w = (t.row(lbl, r, x) for lbl in (G, M, W))
    if g is None or m is None or w is None:
        return []
    length = {lbl: exact(row["path_length_m"], point_names(row)) for lbl, row in ((G, g), (M, m), (W, w))}
    return [Condition(f"{NAMES[lbl]}'s path < w/o IRS's", length[lbl], "<", length[W], "m") for lbl in (G, M)]


def path_gap_m(q_a: np.ndarray, q_b: np.ndarray) -> float:
    """Mean horizontal distance between two (N+1, 3) trajectories, slot by slot, metres."""
    return float(np.mean(np.linalg.norm(np.asarray(q_a)[:, :2] - np.asarray(q_b)[:, :2], axis=1)))


def _c2e(t, x, r):
    rows = [t.row(lbl, rad, x) for rad in (D_KNOWN, D_ROBUST) for lbl in (M, W)]
    if any(row is None for row in rows):
        return []
    m0, w0, m20, w20 = rows
    return [Condition(f"IRS-M-w/o IRS path gap at D_m = {D_ROBUST:g} < at D_m = {D_KNOWN:g}",
                      exact(path_gap_m(m20["q"], w20["q"]), point_names(m20, w20)), "<",
                      exact(path_gap_m(m0["q"], w0["q"]), point_names(m0, w0)), "m")]


def _c3a(t, x, r):
    both = [_rate_gt(G, W)(t, x, r), _rate_gt(M, W)(t, x, r)]
    return [] if not all(both) else both[0] + both[1]


def _c3c(t, x, r):
    out = []
    for lbl in (G, M, W):
        q0, q20 = t.rate(lbl, D_KNOWN, x), t.rate(lbl, D_ROBUST, x)
        if q0 is None or q20 is None:
            return []
        out.append(Condition(f"{NAMES[lbl]} at D_m = {D_ROBUST:g} < at D_m = {D_KNOWN:g}", q20, "<", q0, RATE_UNIT))
    return out


def _c3d(t, x, r):
    qm, qw = _rates(t, x, r, M, W)
    return [] if qm is None or qw is None else [Condition("IRS-M < w/o IRS", qm, "<", qw, RATE_UNIT)]


def _c3e(t, x, r):
    qg, qm, qw = _rates(t, x, r, G, M, W)
    if qg is None or qm is None or qw is None:
        return []
    return [Condition("IRS-G >= both others", qg, ">=", larger(qm, qw), RATE_UNIT)]


def _neighbours(t: SweepTable, label: str, r: float, x: float):
    """(first axis value, previous axis value) of ``label``'s points before x, or None at the first."""
    xs = [v for v in t.axis_values([label], r) if v <= x + 1e-9]
    return None if len(xs) < 2 else (xs[0], xs[-2])


def _c4a(t, x, r):
    nb = _neighbours(t, M, r, x)
    if nb is None:
        return None
    q, q_first, q_prev = t.rate(M, r, x), t.rate(M, r, nb[0]), t.rate(M, r, nb[1])
    if q is None or q_first is None or q_prev is None:
        return []
    rise = q.value - q_first.value
    share = (q.value - q_prev.value) / rise if rise > 0 else math.nan
    return [Condition("IRS-M above its rate at the smallest L", q, ">", q_first, RATE_UNIT),
            Condition(f"last step's share of the rise since the smallest L < {SATURATION_SHARE:g}",
                      Quantity(share, points=_union(q.points, q_prev.points, q_first.points)), "<",
                      exact(SATURATION_SHARE))]


def _c4b(t, x, r):
    nb = _neighbours(t, G, r, x)
    if nb is None:
        return None
    q, q_prev = t.rate(G, r, x), t.rate(G, r, nb[1])
    return [] if q is None or q_prev is None else [
        Condition("IRS-G above its rate at the previous L", q, ">", q_prev, RATE_UNIT)]


def _with_trend(out: list, t, label: str, name: str, r, x, rate, op: str) -> list:
    """out plus "label above (op '>') or below (op '<') its rate at the smallest L" from the second L on;
    [] when that rate is missing."""
    nb = _neighbours(t, label, r, x)
    if nb is None:
        return out
    first = t.rate(label, r, nb[0])
    if first is None:
        return []
    word = "above" if op == ">" else "below"
    return out + [Condition(f"{name} {word} its rate at the smallest L", rate, op, first, RATE_UNIT)]


def _c4c(t, x, r):
    qg, qm, qw = t.rate(G, r, x), t.rate(M, r, x), t.rate(W, r)
    if qg is None or qm is None or qw is None:
        return []
    return _with_trend([Condition("IRS-G > both others", qg, ">", larger(qm, qw), RATE_UNIT)], t, G, "IRS-G", r, x,
                       qg, ">")


def _c4d(t, x, r):
    qm, qw = t.rate(M, r, x), t.rate(W, r)
    if qm is None or qw is None:
        return []
    return _with_trend([Condition("IRS-M < w/o IRS", qm, "<", qw, RATE_UNIT)], t, M, "IRS-M", r, x, qm, "<")


_F2A, _F2B = "Fig. 2(a)", "Fig. 2(b)"
CLAIMS: tuple[ClaimSpec, ...] = (
    ClaimSpec("2a", _F2A, "D_m = 0: IRS-G finally hovers directly above the GN.", PM_AXIS, D_KNOWN, (G,), _c2a,
              trajectory=True),
    ClaimSpec("2b", _F2A, "D_m = 0: IRS-M flies almost along the straight line q0 -> qN.", PM_AXIS, D_KNOWN, (M,), _c2b,
              trajectory=True),
    ClaimSpec("2c", _F2A, "D_m = 0: w/o IRS keeps farthest from the jammer.", PM_AXIS, D_KNOWN, (G, M, W), _c2c,
              trajectory=True),
    ClaimSpec("2d", _F2A, "D_m = 0: both IRS schemes shorten the flying path compared with w/o IRS.", PM_AXIS, D_KNOWN,
              (G, M, W), _c2d, trajectory=True),
    ClaimSpec("2e", _F2B, "D_m = 20: IRS-M's trajectory becomes similar to w/o IRS's.", PM_AXIS, None, (M, W), _c2e,
              trajectory=True),
    ClaimSpec("2f", _F2B, "D_m = 20: deploying the IRS near the GN is still helpful.", PM_AXIS, D_ROBUST, (G, W),
              _rate_gt(G, W), trajectory=True),
    ClaimSpec("3a", "Fig. 3", "D_m = 0: IRS-G and IRS-M both beat w/o IRS.", PM_AXIS, D_KNOWN, (G, M, W), _c3a),
    ClaimSpec("3b", "Fig. 3", "D_m = 0: IRS-G is ahead at low p_m, IRS-M at high p_m (a crossover).", PM_AXIS, D_KNOWN,
              (G, M), _rate_gt(G, M), pattern=CROSSOVER, at_point="IRS-G ahead of IRS-M"),
    ClaimSpec("3c", "Fig. 3", "D_m = 20: the rates of all three schemes decrease compared with D_m = 0.", PM_AXIS, None,
              (G, M, W), _c3c),
    ClaimSpec("3d", "Fig. 3", "D_m = 20: IRS-M becomes lower than w/o IRS.", PM_AXIS, D_ROBUST, (M, W), _c3d),
    ClaimSpec("3e", "Fig. 3", "D_m = 20: IRS-G stays the best scheme.", PM_AXIS, D_ROBUST, (G, M, W), _c3e),
    ClaimSpec("4a", "Fig. 4", "D_m = 0: IRS-M increases at first, then saturates in L.", L_AXIS, D_KNOWN, (M,), _c4a,
              pattern=AT_TOP, at_point="IRS-M has risen and saturated"),
    ClaimSpec("4b", "Fig. 4", "D_m = 0: IRS-G keeps a steady growth in L.", L_AXIS, D_KNOWN, (G,), _c4b),
    ClaimSpec("4c", "Fig. 4", "D_m = 20: IRS-G is far above the other two and still benefits from larger L.", L_AXIS,
              D_ROBUST, (G, M), _c4c),
    ClaimSpec("4d", "Fig. 4", "D_m = 20: IRS-M is below w/o IRS and even decreases as L grows.", L_AXIS, D_ROBUST, (M,),
              _c4d),
)
CLAIM_BY_ID = {c.claim_id: c for c in CLAIMS}


def conditions_at(spec: ClaimSpec, table: SweepTable, x: float, radius: float | None = None) -> list[Condition] | None:
    """The claim's conditions at axis value x, at D_m = radius (default: the paper's D_m of the claim)."""
    return spec.conditions(table, x, spec.radius_m if radius is None else radius)


def claim_points(spec: ClaimSpec, table: SweepTable,
                 radius: float | None = None) -> list[tuple[float, list[Condition]]]:
    """(x, conditions) at every axis value where the claim is defined, in axis order."""
    r = spec.radius_m if radius is None else radius
    out = []
    for x in table.axis_values(spec.labels, r):
        conds = conditions_at(spec, table, x, r)
        if conds is not None:
            out.append((x, conds))
    return out


def _aggregate(spec: ClaimSpec, points: list[tuple[float, list[Condition]]]) -> list[tuple[float, list[Condition]]]:
    """The points and conditions that decide the claim over the whole axis (its pattern)."""
    pts = [(x, c) for x, c in points if c]
    if spec.pattern == EVERYWHERE or not pts:
        return pts
    if spec.pattern == AT_TOP:
        return pts[-1:]
    if len(pts) < 2:
        return []
    (lo, c_lo), (hi, c_hi) = pts[0], pts[-1]
    return [(lo, c_lo), (hi, [c.negated() for c in c_hi])]


def evidence(points: list[tuple[float, list[Condition]]], axis: str) -> str:
    """The numbers behind a verdict: per condition, its two sides at each point (``x: lhs vs rhs``)."""
    sym, unit = AXIS_SYMBOL[axis]
    by_name: dict[str, list[str]] = {}
    for x, conds in points:
        for c in conds:
            by_name.setdefault(c.name, []).append(f"{x:g}: {c.describe()}" + (f" {c.unit}" if c.unit else ""))
    if not by_name:
        return "no point with the schemes this claim compares"
    return ("; ".join(f"{name}: " + ", ".join(vals) for name, vals in by_name.items())
            + f" (by {sym}{' in ' + unit if unit else ''})")



def decide(spec: ClaimSpec, table: SweepTable) -> Claim:
    """The claim over every point of the table, at the paper's D_m (the report's verdict)."""
    pts = _aggregate(spec, claim_points(spec, table))
    conds = [c for _, c in pts for c in c]
    ev = evidence(pts, spec.axis)
    if spec.at_point:
        ev = f"{spec.at_point}, at the first and (negated) at the last point: {ev}" if spec.pattern == CROSSOVER else \
            f"{spec.at_point}, at the last point: {ev}"
    return Claim(spec.claim_id, spec.figure, spec.text, ev, verdict(conds), spec.axis, spec.radius_m,
                 tuple((x, tuple(c)) for x, c in pts))


# -- trajectory descriptors (Fig. 2) --------------------------------------------------------------
def trajectory_stats(q_m: np.ndarray, gn_m: np.ndarray, jammer_m: np.ndarray) -> dict:
    """Path length, hover share above the GN and mean horizontal distance to the jammer of a (N+1, 3) path."""
    q = np.asarray(q_m)
    steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
    slots = q[1:, :2]
    return {
        "path_length_m": float(steps.sum()),
        "hover_share": float(np.mean(np.linalg.norm(slots - gn_m[:2], axis=1) <= HOVER_RADIUS_M)),
        "mean_jammer_distance_m": float(np.mean(np.linalg.norm(slots - jammer_m[:2], axis=1))),
        "straight_length_m": float(np.linalg.norm(q[-1] - q[0])),
    }


def fig2_stats(summary: pd.DataFrame, results_dir: str | Path) -> pd.DataFrame:
    """The summary's finished points with their trajectory descriptors (:func:`trajectory_stats`) and
    trajectories (column ``q``, (N+1, 3) arrays), one row per point."""
    rows = []
    for _, r in _ok(summary).iterrows():
        sol, _, system = read_point(Path(results_dir) / r["point"])
        st = trajectory_stats(sol.q_m, system.gn_m, system.jammer_center_m)
        rows.append({**r.to_dict(), **st, "q": sol.q_m})
    return pd.DataFrame(rows)


def _figure_claims(prefix: str, table: SweepTable) -> list[Claim]:
    return [decide(spec, table) for spec in CLAIMS if spec.claim_id.startswith(prefix)]


def fig2_claims(stats: pd.DataFrame) -> list[Claim]:
    """Claims 2a-2f of Fig. 2 (L = 100, p_m = 30 dBm) from the trajectory descriptors of :func:`fig2_stats`.

    2a: with D_m = 0 IRS-G hovers above the GN (at least HOVER_SHARE of the slots within HOVER_RADIUS_M
    of it); 2b: IRS-M's path is at most STRAIGHT_RATIO x the straight line; 2c: w/o IRS keeps the largest
    mean distance to the jammer; 2d: both IRS paths are shorter than w/o IRS's; 2e: with D_m = 20 the
    IRS-M path comes closer to w/o IRS's than with D_m = 0; 2f: with D_m = 20 IRS-G's rate exceeds w/o IRS's.
    """
    if PM_AXIS not in stats:
        return [Claim(s.claim_id, s.figure, s.text, "no trajectories", NO_DATA) for s in CLAIMS
                if s.claim_id.startswith("2")]
    return _figure_claims("2", SweepTable(stats, PM_AXIS))


def fig3_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims 3a-3e of Fig. 3 (rate versus p_m) from the sweep summary, compared point by point in p_m.

    3a: with D_m = 0 both IRS schemes beat w/o IRS; 3b: IRS-G ahead at the lowest p_m, IRS-M at the
    highest (a crossover); 3c: every scheme's rate is lower at D_m = 20 than at D_m = 0; 3d: with
    D_m = 20 IRS-M is below w/o IRS; 3e: with D_m = 20 IRS-G is the best of the three.
    """
    return _figure_claims("3", SweepTable(df, PM_AXIS))


def fig4_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims 4a-4d of Fig. 4 (rate versus L) from the sweep summary.

    4a: with D_m = 0 IRS-M rises and saturates (at the largest L, the last L step gives less than
    SATURATION_SHARE of the rise since the smallest L); 4b: IRS-G rises at every step; 4c: with
    D_m = 20 IRS-G is above both others at every L and above its rate at the smallest L; 4d: with
    D_m = 20 IRS-M is below w/o IRS at every L and below its rate at the smallest L.
    """
    return _figure_claims("4", SweepTable(df, L_AXIS))


# -- b-bit phases (not the paper's: params/phase_bits.yaml) ----------------------------------------
BITS_FIGURE = "b-bit phases"
BITS_PAIRS = ((G, QG), (M, QM))      # (the design for the alphabet, the continuous design rounded to it)


def at_bits(df: pd.DataFrame, bits: float | None) -> SweepTable:
    """The points of a b-bit phases' summary with ``bits`` phase bits (None: continuous phases, an empty
    ``phase_bits`` cell, and the points without IRS), as a table looked up by label and D_m."""
    col = df[BITS_AXIS].astype(float) if BITS_AXIS in df else pd.Series(math.nan, index=df.index)
    sel = col.isna() if bits is None else np.isclose(col, bits)
    return SweepTable(df[sel], BITS_AXIS)


def phase_bits_values(df: pd.DataFrame) -> list[float]:
    """The finite phase-bit values of a summary's points (failed ones included), sorted."""
    return sorted({float(v) for v in df[BITS_AXIS].dropna()}) if BITS_AXIS in df else []


def _claim(claim_id: str, text: str, points: list[tuple[float, list[Condition]]]) -> Claim:
    pts = [(x, c) for x, c in points if c]
    conds = [c for _, cs in pts for c in cs]
    return Claim(claim_id, BITS_FIGURE, text, evidence(pts, BITS_AXIS), verdict(conds), BITS_AXIS, None,
                 tuple((x, tuple(c)) for x, c in pts))


def _cba(df: pd.DataFrame) -> list[tuple[float, list[Condition]]]:
    out = []
    for b in phase_bits_values(df):
        t, conds = at_bits(df, b), []
        for designed, rounded in BITS_PAIRS:
            for r in t.radii():
                qd, qr = t.rate(designed, r), t.rate(rounded, r)
                if qd is not None and qr is not None:
                    conds.append(Condition(f"{NAMES[designed]} designed for the alphabet >= rounded, D_m = {r:g}",
                                           qd, ">=", qr, RATE_UNIT))
        out.append((b, conds))
    return out


def _cbb(df: pd.DataFrame) -> list[tuple[float, list[Condition]]]:
    t, cont, conds = at_bits(df, CLOSE_BITS), at_bits(df, None), []
    for designed, _ in BITS_PAIRS:
        for r in t.radii():
            qb, qc = t.rate(designed, r), cont.rate(designed, r)
            if qb is not None and qc is not None:
                less = Quantity(qc.value - CLOSE_BITS_GAP_BPS_HZ, qc.lower - CLOSE_BITS_GAP_BPS_HZ, points=qc.points)
                conds.append(Condition(f"{NAMES[designed]} with {CLOSE_BITS} bits >= continuous - "
                                       f"{CLOSE_BITS_GAP_BPS_HZ:g}, D_m = {r:g}", qb, ">=", less, RATE_UNIT))
    return [(float(CLOSE_BITS), conds)]


def phase_bits_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims Ba-Bb of the b-bit phases (not the paper's) from that sweep's summary (column ``phase_bits``,
    empty for continuous phases), at every deployment and D_m of its points.

    Ba: at every b the design for the alphabet (proposed with design.phase_bits) is at least as good as the
    continuous design rounded to it (quantised); nothing guarantees it (after Algorithm 2 the two designs
    have different trajectories and powers, docs/p2_phases.md), the results decide it. Bb: with CLOSE_BITS
    bits the design is at most CLOSE_BITS_GAP_BPS_HZ below the continuous one.
    """
    return [
        _claim("Ba", "Not in the paper: designing the phases for the b-bit alphabet does at least as well as rounding "
                     "the continuous design, at every b, deployment and D_m.", _cba(df)),
        _claim("Bb", f"Not in the paper: {CLOSE_BITS}-bit phases come within {CLOSE_BITS_GAP_BPS_HZ:g} {RATE_UNIT} of "
                     "continuous phases, for both deployments and D_m.", _cbb(df)),
    ]


# -- K jammers (not the paper's: params/jammers.yaml) ----------------------------------------------
JAMMERS_FIGURE = "K jammers"
JAMMERS_SCHEMES = (G, M, W)


def _jammers_claim(claim_id: str, text: str, points: list[tuple[float, list[Condition]]]) -> Claim:
    pts = [(x, c) for x, c in points if c]
    conds = [c for _, cs in pts for c in cs]
    return Claim(claim_id, JAMMERS_FIGURE, text, evidence(pts, JAMMERS_AXIS), verdict(conds), JAMMERS_AXIS, None,
                 tuple((x, tuple(c)) for x, c in pts))


def _cja(t: SweepTable) -> list[tuple[float, list[Condition]]]:
    ks = t.axis_values(JAMMERS_SCHEMES)
    out = []
    for fewer, more in zip(ks, ks[1:]):
        conds = []
        for label in JAMMERS_SCHEMES:
            for r in t.radii():
                qa, qb = t.rate(label, r, fewer), t.rate(label, r, more)
                if qa is not None and qb is not None:
                    conds.append(Condition(f"{NAMES[label]} with {fewer:g} > with {more:g} jammers, D_m = {r:g}",
                                           qa, ">", qb, RATE_UNIT))
        out.append((more, conds))
    return out


def _cjb(t: SweepTable) -> list[tuple[float, list[Condition]]]:
    out = []
    for k in t.axis_values((G, W)):
        conds = []
        for r in t.radii():
            qg, qw = t.rate(G, r, k), t.rate(W, r, k)
            if qg is not None and qw is not None:
                conds.append(Condition(f"{NAMES[G]} > {NAMES[W]}, D_m = {r:g}", qg, ">", qw, RATE_UNIT))
        out.append((k, conds))
    return out


def jammers_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims Ja-Jb of K jammers (not the paper's) from that sweep's summary (column ``n_jammers``), at every D_m
    of its points, on the certified per-slot worst rate.

    Ja: each added jammer lowers the rate of every scheme (IRS-G, IRS-M, w/o IRS): at every step K -> K + 1 of
    the axis. More interference can only lower a fixed design's rate, but each K has its own design, so the
    results decide it. Jb: IRS-G stays above w/o IRS at every K. Only IRS-G: at D_m = 20 the paper finds IRS-M
    below w/o IRS already with one jammer (claim 4d), so IRS-M has no advantage to keep.
    """
    t = SweepTable(df, JAMMERS_AXIS) if JAMMERS_AXIS in df else None
    ja, jb = (_cja(t), _cjb(t)) if t is not None else ([], [])
    return [
        _jammers_claim("Ja", "Not in the paper: each added jammer lowers the certified per-slot worst rate of every "
                             "scheme (IRS-G, IRS-M, w/o IRS), at every D_m.", ja),
        _jammers_claim("Jb", "Not in the paper: IRS-G keeps its advantage over w/o IRS as jammers are added, at every "
                             "K (and D_m).", jb),
    ]


# -- the paper's claims under each IRS channel model ---------------------------------------------
FAR_FIELD, EXACT = "far_field", "exact"
MODEL_SWEEPS: dict[str, dict[str, str]] = {
    # channel model -> the sweep of each figure (by the claims' first digit) designed and certified on it:
    # the paper's figures (far field, eq. 7-8) and the same axes on the spherical wave (params/exact_fig*.yaml)
    FAR_FIELD: {"2": "fig2", "3": "fig3", "4": "fig4"},
    EXACT: {"2": "exact_fig2", "3": "exact_fig3", "4": "exact_fig4"},
}
MODEL_NAMES = {FAR_FIELD: "far field", EXACT: "exact"}


def model_sweep(channel_model: str, figure: str) -> str:
    """The sweep of figure ``figure`` ("2", "3", "4") under ``channel_model`` (:data:`MODEL_SWEEPS`)."""
    return MODEL_SWEEPS[channel_model][figure]


def paper_claims(results_dir: str | Path, channel_model: str = FAR_FIELD) -> list[Claim]:
    """Claims 2a-4d decided on the sweeps of one channel model (:data:`MODEL_SWEEPS`: fig2/fig3/fig4 for the far
    field, exact_fig2/3/4 for the exact channel), with the same claim functions, from the summaries under
    results_dir that exist (Fig. 2's with its points, for the trajectories)."""
    r = Path(results_dir)
    sweeps = MODEL_SWEEPS[channel_model]
    out: list[Claim] = []
    if (r / f"{sweeps['2']}.csv").is_file():
        out += fig2_claims(fig2_stats(read_summary(r / f"{sweeps['2']}.csv"), r / sweeps["2"]))
    if (r / f"{sweeps['3']}.csv").is_file():
        out += fig3_claims(read_summary(r / f"{sweeps['3']}.csv"))
    if (r / f"{sweeps['4']}.csv").is_file():
        out += fig4_claims(read_summary(r / f"{sweeps['4']}.csv"))
    return out


def all_claims(results_dir: str | Path) -> list[Claim]:
    """Every claim from the summaries under results_dir (fig2.csv with its points, fig3.csv, fig4.csv: the
    paper's far-field model; the b-bit phases' claims from phase_bits.csv, the K jammers' from jammers.csv).
    The same claims on the exact channel: ``paper_claims(results_dir, EXACT)``."""
    r = Path(results_dir)
    out: list[Claim] = paper_claims(r, FAR_FIELD)
    if (r / "phase_bits.csv").is_file():
        out += phase_bits_claims(read_summary(r / "phase_bits.csv"))
    if (r / "jammers.csv").is_file():
        out += jammers_claims(read_summary(r / "jammers.csv"))
    return out
