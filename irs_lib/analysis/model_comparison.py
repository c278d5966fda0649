"""Do the paper's conclusions survive the exact channel? Every claim decided under both IRS channel models.

The claims 2a-4d are decided twice with the same claim functions (:mod:`irs_lib.analysis.claims`): on the
far-field sweeps (fig2, fig3, fig4: the paper's eq. 7-8) and on the same axes designed and certified on the
exact spherical-wave channel (exact_fig2, exact_fig3, exact_fig4; :data:`irs_lib.analysis.claims.MODEL_SWEEPS`).
Where a claim's verdict differs, :func:`reason` builds the reason from the numbers, nothing typed by hand:

- the comparison that decides the claim under the exact channel (the failing one with the most negative
  margin, else the tightest) beside the same comparison under the far field, both sides and margins;
- what each compared point's certified per-slot worst rate gained or lost under the exact channel (the two
  sweeps have the same point names: the same scheme, D_m, p_m and L);
- for each IRS deployment among them, what the model changes in the two quantities of
  :mod:`irs_lib.analysis.mechanisms`, at the point above the GN: the largest GN signal gain its reflection can
  give (all elements co-phased: 20 log10(1 + sum_l |h_gr,l| |h_ru,l| / |h_gu|)) and the most jamming it can add
  over the admissible region (the evaluator's certified bound of the model,
  :meth:`irs_lib.model.channel_model.ChannelModel.jamming_gain_upper_bound`, against the direct jamming alone).
  A lower signal gain under the exact channel is GN-IRS gain lost to the near field; a lower jamming bound is
  reflected jamming the plane wave overstated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import (
    EXACT,
    FAR_FIELD,
    MODEL_NAMES,
    Claim,
    Condition,
    model_sweep,
    paper_claims,
)
from irs_lib.analysis.vocabulary import AXIS_SYMBOL, METRIC, NAMES, RATE_UNIT, is_holding
from irs_lib.core.geometry import distance_m
from irs_lib.io.results import read_point, read_summary
from irs_lib.model.channel_model import channel_model_of, with_channel_model
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System

COMPARISON_COLUMNS = ["claim", "figure", "text", "far_field", "exact", "same_verdict", "same_outcome", "reason"]


@dataclass(frozen=True)
class ReflectionBounds:
    """What one IRS deployment's reflection can do at a UAV position under one channel model: the largest GN
    signal gain (dB, all elements co-phased) and the largest added jamming over the admissible region (dB over
    the direct jamming alone, the evaluator's certified bound)."""

    signal_gain_db: float
    jamming_gain_db: float


def reflection_bounds(system: System, uav_m=None) -> ReflectionBounds:
    """:class:`ReflectionBounds` of the system's IRS under its own channel model (``system.channel_model``) and
    admissible region, at ``uav_m`` (3,) metres (default: above the GN at the UAV height)."""
    q = (np.array([system.gn_m[0], system.gn_m[1], system.uav_height_m]) if uav_m is None
         else np.asarray(uav_m, dtype=float))
    model = channel_model_of(system)
    amp_gr = np.abs(model.irs_channel(system.gn_m, system))             # (L,) GN -> element
    amp_ru = np.abs(model.irs_channel(q, system))                       # (L,) element -> UAV (reciprocal)
    direct = math.sqrt(system.rho) / float(distance_m(q, system.gn_m))
    signal = 20.0 * math.log10(1.0 + float(np.sum(amp_gr * amp_ru)) / direct)
    region = JammerRegion.from_system(system)
    d_mu = max(float(region.closest_distance_m(q[None, :])[0]), 1e-12)
    bound = float(model.jamming_gain_upper_bound(system, q[None, :], region)[0])
    jamming = 10.0 * math.log10(bound / (system.rho / d_mu**2))
    return ReflectionBounds(signal, jamming)


def _under(system: System, channel_model: str) -> System:
    """The system under the named model (on the model's own region): a far-field point's system as it is."""
    return system if system.channel_model == channel_model else with_channel_model(system, channel_model)


def _where(claim: Claim, x: float) -> str:
    sym, unit = AXIS_SYMBOL.get(claim.axis, ("", ""))
    radius = (f"D_m = {claim.radius_m:g} m" if claim.radius_m is not None else "D_m = 0 against 20 m")
    return (f"{sym} = {x:g}{' ' + unit if unit else ''}, " if sym else "") + radius


def _condition_at(claim: Claim, name: str, x: float) -> Condition | None:
    for px, conds in claim.points:
        if np.isclose(px, x):
            for c in conds:
                if c.name == name:
                    return c
    return None


def _side(c: Condition) -> str:
    unit = f" {c.unit}" if c.unit else ""
    return f"{c.describe()}{unit} (margin {c.margin:+.3g}{unit})"


def _rates(results_dir: Path, sweep: str) -> pd.DataFrame | None:
    csv = results_dir / f"{sweep}.csv"
    if not csv.is_file():
        return None
    df = read_summary(csv)
    return df[df["status"] != "failed"].set_index("point") if "point" in df else None


def reason(claim_id: str, far: Claim | None, exact: Claim | None, results_dir: str | Path) -> str:
    """Why the claim's verdict differs between the channel models, as sentences built from the results (see the
    module docstring); empty when a model has no verdict for it."""
    if far is None or exact is None:
        return ""
    r = Path(results_dir)
    out = []
    deciding = exact.deciding or far.deciding
    if deciding is None:
        return f"{claim_id}: no comparison could be formed under either channel model."
    name, x, what = deciding.condition.name, deciding.x, "Deciding comparison"
    # the comparison whose outcome the model changes (holds under one model only, or certified under one only),
    # the one whose margin moves most; the exact channel's deciding comparison when none does
    moved = []
    for px, conds in exact.points:
        for c in conds:
            other = _condition_at(far, c.name, px)
            if other is not None and (c.holds != other.holds or c.decided != other.decided):
                moved.append((abs(c.margin - other.margin), c.name, px))
    if moved:
        _, name, x = max(moved)
        what = "The comparison the channel model changes most"
    c_ex, c_ff = _condition_at(exact, name, x), _condition_at(far, name, x)
    head = f"{what}, {name} at {_where(exact, x)}:"
    parts = []
    if c_ex is not None:
        parts.append(f"exact {_side(c_ex)}")
    if c_ff is not None:
        parts.append(f"far field {_side(c_ff)}")
    out.append(head + " " + "; ".join(parts) + ".")
    if c_ex is not None and c_ff is not None and c_ex.holds == c_ff.holds and c_ex.decided != c_ff.decided:
        out.append("It holds or fails alike under both; the certified brackets "
                   + ("separate its sides only under the exact channel." if c_ex.decided
                      else "separate its sides only under the far field."))
    # what each compared point's certified rate did, and what the model changes in the reflections there
    fig = claim_id[:1]
    ff_rates, ex_rates = _rates(r, model_sweep(FAR_FIELD, fig)), _rates(r, model_sweep(EXACT, fig))
    points = tuple(dict.fromkeys((c_ex.points if c_ex is not None else ()) + (c_ff.points if c_ff is not None else ())))
    shifts, deployments = [], {}
    for p in points:
        if ff_rates is None or ex_rates is None or p not in ff_rates.index or p not in ex_rates.index:
            continue
        label = str(ex_rates.loc[p, "label"])
        delta = float(ex_rates.loc[p, METRIC]) - float(ff_rates.loc[p, METRIC])
        shifts.append(f"{NAMES.get(label, label)} at D_m = {float(ex_rates.loc[p, 'jammer_radius_m']):g} m "
                      f"{delta:+.3f}")
        if int(ex_rates.loc[p, "n_elements"]) > 0 and label not in deployments:
            deployments[label] = p
    if shifts:
        out.append(f"Certified per-slot worst rate, exact minus far field, at those points: {', '.join(shifts)} "
                   f"{RATE_UNIT}.")
    for label, p in deployments.items():
        try:
            system = read_point(r / model_sweep(EXACT, fig) / p)[2]
        except Exception:          # noqa: BLE001 - a point without its files gives no mechanism, not an error
            continue
        ex_b = reflection_bounds(_under(system, EXACT))
        ff_b = reflection_bounds(_under(system, FAR_FIELD))
        name_ = NAMES.get(label, label)
        d_sig, d_jam = ex_b.signal_gain_db - ff_b.signal_gain_db, ex_b.jamming_gain_db - ff_b.jamming_gain_db
        sig = (f"{name_} loses {-d_sig:.3g} dB of its GN-IRS gain to the near field" if d_sig < 0
               else f"{name_} gains {d_sig:.3g} dB of GN-IRS gain in the near field")
        jam = (f"the plane wave overstated its reflected jamming by {-d_jam:.3g} dB" if d_jam < 0
               else f"the plane wave understated its reflected jamming by {d_jam:.3g} dB")
        out.append(f"{name_} (L = {system.n_elements}) above the GN: its reflection can raise the GN's signal by at "
                   f"most {ex_b.signal_gain_db:.3g} dB exact against {ff_b.signal_gain_db:.3g} dB far field ({sig}), "
                   f"and add at most {ex_b.jamming_gain_db:.3g} dB of jamming against {ff_b.jamming_gain_db:.3g} dB "
                   f"({jam}).")
    return " ".join(out)


def compare_claims(results_dir: str | Path) -> pd.DataFrame:
    """One row per claim decided under either channel model: columns :data:`COMPARISON_COLUMNS` (far_field and
    exact: the verdicts, an empty string where a model's sweep is missing; same_verdict; same_outcome: whether
    it holds under both or under neither, whatever the brackets; reason: :func:`reason` where the verdicts
    differ). Empty without the exact sweeps."""
    r = Path(results_dir)
    far = {c.claim_id: c for c in paper_claims(r, FAR_FIELD)}
    exact = {c.claim_id: c for c in paper_claims(r, EXACT)}
    if not exact:
        return pd.DataFrame(columns=COMPARISON_COLUMNS)
    rows = []
    for cid in dict.fromkeys([*far, *exact]):
        f, e = far.get(cid), exact.get(cid)
        vf, ve = (f.verdict if f else ""), (e.verdict if e else "")
        spec = f or e
        rows.append({"claim": cid, "figure": spec.figure, "text": spec.text, "far_field": vf, "exact": ve,
                     "same_verdict": vf == ve, "same_outcome": is_holding(vf) == is_holding(ve),
                     "reason": "" if vf == ve else reason(cid, f, e, r)})
    return pd.DataFrame(rows, columns=COMPARISON_COLUMNS)


def comparison_sentence(table: pd.DataFrame) -> str:
    """How many claims keep their verdict under the exact channel, and which change (computed)."""
    if table.empty:
        return ""
    changed = table[~table["same_verdict"]]
    flipped = table[~table["same_outcome"]]
    txt = (f"{len(table) - len(changed)} of {len(table)} claims keep their verdict under the exact channel"
           + (f"; {len(changed)} change ({', '.join(changed['claim'])})" if len(changed) else ""))
    if len(changed):
        txt += (f", of which {len(flipped)} ({', '.join(flipped['claim'])}) between holding and not holding"
                if len(flipped) else ", each only in how certain it is")
    return txt + f". Models: {MODEL_NAMES[FAR_FIELD]} (fig2-4), {MODEL_NAMES[EXACT]} (exact_fig2-4)."
