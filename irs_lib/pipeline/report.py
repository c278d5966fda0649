"""The report: one self-contained HTML page (figures embedded as SVG) written from the result files.

Sections: the paper's claims with the numbers that decide them and computed verdicts
(:mod:`irs_lib.analysis.claims`), the same claims under the exact spherical-wave channel with the computed reason
wherever a verdict differs (:mod:`irs_lib.analysis.model_comparison`), the figures, where the noise- and
jamming-limited regimes lie, what
robustness buys, the assumptions table (generated from ``params/``), per-run solver statuses,
iterations, wall times and SDR gaps, the deviations from the printed paper, and the environment.

A table of contents opens the page; every section, claim and figure has an anchor
(``report.html#section-runs``, ``report.html#claim-3d``, ``report.html#figure-fig3_rate_vs_pm``). A
claim's row shows its smallest margin and where it occurs, folds out every point, and links to its
figure, the executed notebook and the result files of the points that decide it (relative links, so
they resolve from the report's folder). Empty table cells show a dash; wide tables scroll in their
own box, so the page is never wider than the window.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import os
import platform
import re
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from irs_lib.analysis.ablations import (
    ABLATIONS,
    ablation_sentence,
    ablations_from_results,
    channel_model_points,
    channel_model_summary,
    claims_sentence,
)
from irs_lib.analysis.claims import AT_TOP, CLAIM_BY_ID, CROSSOVER, Claim, Condition, Tightest, all_claims
from irs_lib.analysis.claims_map import claims_map_from_results, holding_ranges
from irs_lib.analysis.mechanisms import (
    above_gn_m,
    context_from_results,
    jamming_noise_crossover_dbm,
    mechanisms,
)
from irs_lib.analysis.model_comparison import compare_claims, comparison_sentence
from irs_lib.analysis.vocabulary import AXIS_SYMBOL, BITS_AXIS, D_KNOWN, D_ROBUST, JAMMERS_AXIS, VERDICT_COLOR
from irs_lib.config.loading import load_params
from irs_lib.core.units import w_to_dbm
from irs_lib.io import atomic
from irs_lib.io.results import read_csv, read_json, read_point, read_summary

FIGURES = [
    ("fig2_trajectories", "Fig. 2: UAV trajectories (D_m = 0 left, D_m = 20 m right; far field above, the exact "
                          "channel below)"),
    ("fig3_rate_vs_pm", "Fig. 3: rate versus the jammer power p_m (far field solid, the exact channel dashed)"),
    ("fig4_rate_vs_L", "Fig. 4: rate versus the number of IRS elements L (far field solid, the exact channel dashed)"),
    ("convergence", "Convergence of Algorithm 2 (Fig. 2 runs)"),
    ("robustness", "What robustness buys, and how the worst case moves with the admissible region"),
    ("claims_map", "The paper's claims over every regime point, far field above and the exact channel below: verdict "
                   "per claim and p_m (Fig. 2, 3 claims) or L "
                   "(Fig. 4)"),
    ("ablations", "Ablations of the paper's choices: max-min phases, robustness along p_m, the cascade convention, the "
                  "spherical-wave channel"),
    ("phase_bits", "b-bit IRS phases (not in the paper): rate versus the phase resolution b, the design for the "
                   "alphabet against the continuous design rounded to it"),
    ("jammers", "K jammers (not in the paper): the certified per-slot worst rate with K = 1, 2, 3 jammers, IRS-G, "
                "IRS-M (near the strongest jammer) and w/o IRS; the static worst case's certified bracket with its "
                "converged flag"),
]
SWEEPS = (["fig2", "fig3", "fig4", "robustness"] + [a.sweep for a in ABLATIONS] + ["phase_bits", "jammers"]
          + ["exact_fig2", "exact_fig3", "exact_fig4"])
MIN_DISTANCE_CSV = "robustness/min_distance.csv"     # under the results folder (written by the robustness sweep)
LOCK_FILE = "environment.lock"
PACKAGES = ["numpy", "scipy", "cvxpy", "clarabel", "scs", "pandas", "matplotlib", "pydantic", "papermill", "dvc",
            "rerun-sdk", "dask", "distributed"]
# the sweep (results/<sweep>.csv, results/<sweep>/<point>) and the figure (FIGURES) of each claim, by its first digit
CLAIM_SOURCES = {"2": ("fig2", "fig2_trajectories"), "3": ("fig3", "fig3_rate_vs_pm"), "4": ("fig4", "fig4_rate_vs_L"),
                 "B": ("phase_bits", "phase_bits"), "J": ("jammers", "jammers")}
DASH = "\u2014"           # what an empty cell shows (a missing value, no event, a point without the column)
STYLE = (
    "body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.4;"
    "overflow-wrap:break-word}"
    ".wide{overflow-x:auto;max-width:100%;margin:1em 0}.wide.long{overflow-y:auto;max-height:80vh}"
    ".wide.long thead th{position:sticky;top:0;box-shadow:0 1px 0 #bbb}"
    "table{border-collapse:collapse;font-size:0.85em}"
    "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}th{background:#eee;text-align:left}"
    "pre{white-space:pre-wrap;overflow-wrap:anywhere}code{overflow-wrap:anywhere}"
    "img{max-width:100%;height:auto;border:1px solid #ddd}figure{margin:1.5em 0}.missing{color:#b00}"
    "[id]{scroll-margin-top:0.5em}:target{background:#fff6cc}"
    "nav#toc{border:1px solid #ccc;background:#fafafa;padding:0.5em 1.5em;margin:1em 0}"
    "nav#toc ol{margin:0.2em 0}nav#toc .claims a{margin-right:0.6em}"
    "table.claims{font-size:0.85em}table.claims td.numbers{min-width:22em}"
    "table.claims td.links{min-width:12em;overflow-wrap:anywhere}"
    "table.claims a.anchor{font-weight:bold;text-decoration:none}"
    "p.deciding{margin:0 0 0.3em 0}ul.others{margin:0.2em 0;padding-left:1.2em}"
    "details table{font-size:0.95em;margin:0.3em 0}summary{cursor:pointer;color:#225}"
)


def _cell(v) -> str:
    """One table cell's text: a dash for a missing value (None, NaN, an empty or "nan"/"None" string, an
    empty list), a list as its comma-separated values."""
    if v is None or (isinstance(v, str) and v.strip() in ("", "nan", "NaN", "None")):
        return DASH
    if isinstance(v, (list, tuple, np.ndarray)):
        return ", ".join(_cell(x) for x in v) or DASH
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (float, np.floating)):
        return DASH if np.isnan(v) else f"{v:.4g}"
    return str(v)


LONG_TABLE = 30           # rows above which a table's box also scrolls down (its header and scroll bar stay in view)


def _table(df: pd.DataFrame, cls: str = "") -> str:
    """A DataFrame as an HTML table (floats to 4 significant digits, a dash for a missing value) inside a
    box that scrolls sideways when the table is wider than the page (and down, with the header kept in
    view, when it has more than LONG_TABLE rows)."""
    shown = pd.DataFrame({c: [_cell(v) for v in df[c]] for c in df.columns}, columns=df.columns)
    box = "wide long" if len(df) > LONG_TABLE else "wide"
    return f'<div class="{box}">{shown.to_html(index=False, escape=True, classes=cls)}</div>'


def _figure_image(figures_dir: Path, name: str, alt: str) -> str:
    """The figure ``name``.svg embedded as a data URI (vector: sharp at every zoom, and the page stays one file)."""
    path = figures_dir / f"{name}.svg"
    if not path.is_file():
        return f'<p class="missing">missing figure: {html.escape(str(path))}</p>'
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(alt)}" src="data:image/svg+xml;base64,{data}">'


def _heading(level: int, anchor: str, title: str) -> str:
    """A section heading with its anchor (the table of contents lists every h2 and h3 that has one)."""
    return f'<h{level} id="{html.escape(anchor)}">{html.escape(title)}</h{level}>'


def claim_anchor(claim_id: str) -> str:
    return f"claim-{claim_id}"


def figure_anchor(name: str) -> str:
    return f"figure-{name}"


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def assumptions_table(params_dir: str | Path) -> pd.DataFrame:
    """Every named assumption of every parameter file: file, parameter, value, reason."""

    rows = []
    for f in sorted(Path(params_dir).glob("*.yaml")):
        if f.name == "pipeline.yaml":
            continue
        p = load_params(f)
        flat = _flatten(p.model_dump(mode="json"))
        own = yaml.safe_load(f.read_text()).get("assumptions", {}) or {}
        for path, reason in own.items():
            rows.append({"file": f.name, "parameter": path, "value": json.dumps(flat.get(path)), "reason": reason})
    return pd.DataFrame(rows)


def runs_table(results_dir: Path) -> pd.DataFrame:
    """One row per run: status, iterations, the design-side objective (what Algorithm 2 selected on)
    beside the reported per-slot worst rate (certified under the run's channel model and convention: column
    evaluator) and their difference, the certified brackets, wall time,
    P3 statuses, the largest SDR gap and any events."""
    rows = []
    for sweep in SWEEPS:
        csv = results_dir / f"{sweep}.csv"
        if not csv.is_file():
            continue
        for _, r in read_summary(csv).iterrows():
            d = results_dir / sweep / str(r["point"])
            wall = np.nan
            if (d / "timing.json").is_file():
                wall = read_json(d / "timing.json").get("wall_s", np.nan)
            p3 = ""
            if (d / "history.csv").is_file():
                h = read_csv(d / "history.csv")
                p3 = ", ".join(sorted({str(s) for s in h["p3_status"].dropna() if str(s) not in ("start", "")}))
            rows.append({
                "sweep": sweep, "point": r["point"], "status": r.get("status"),
                "iterations": r.get("ao_iterations"), "accepted": r.get("ao_accepted_iterations"),
                "design-side objective": r.get("design_objective_bps_hz"),
                "evaluator": r.get("evaluator"),
                "reported per-slot worst": r.get("rate_per_slot_worst_bps_hz"),
                "design-side minus reported": r.get("design_minus_certified_bps_hz"),
                "per-slot bracket": r.get("per_slot_bracket_width_bps_hz"),
                "static bracket": r.get("static_bracket_width_bps_hz"),
                "certified": r.get("certify_converged"),
                "wall time (s)": wall, "P3 statuses": p3, "max SDR gap (dB)": r.get("sdr_gap_db_max"),
                "events / failure": r.get("events") if isinstance(r.get("events"), str) else r.get("failure", ""),
            })
    return pd.DataFrame(rows)


def _finished_points(results_dir: Path, sweep: str) -> pd.DataFrame | None:
    """The summary rows of a sweep's points that did not fail (None if there are none)."""
    csv = results_dir / f"{sweep}.csv"
    if not csv.is_file():
        return None
    df = read_summary(csv)
    ok = df[df["status"] != "failed"]
    return None if ok.empty else ok


def regime_note(results_dir: Path) -> str:
    """Where the received jamming equals the noise, from the fig3 points' own parameters."""
    ok = _finished_points(results_dir, "fig3")
    if ok is None:
        return ""
    _, _, s = read_point(results_dir / "fig3" / ok.iloc[0]["point"])
    above_gn = above_gn_m(s)
    d = float(np.linalg.norm(above_gn - s.jammer_center_m))
    pm_star_dbm = float(jamming_noise_crossover_dbm(s, above_gn))
    return (f"With the UAV above the GN ({d:.0f} m from the jammer's centre) the direct jamming p_m rho / d^2 equals "
            f"the noise power {float(w_to_dbm(s.noise_w)):.1f} dBm at p_m = {pm_star_dbm:.1f} dBm: below it the link "
            f"is noise-limited, above it jamming-limited. The Fig. 3 axis spans {ok['jammer_power_dbm'].min():g} to "
            f"{ok['jammer_power_dbm'].max():g} dBm.")


def _md_table_to_html(md: str) -> str:
    lines = [ln for ln in md.splitlines() if ln.strip().startswith("|")]
    other = "\n".join(ln for ln in md.splitlines() if not ln.strip().startswith("|") and not ln.startswith("#")).strip()
    if len(lines) < 2:
        return f"<pre>{html.escape(md)}</pre>"
    cells = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]
    head, body = cells[0], cells[2:]
    out = "<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr></thead><tbody>"
    out += "".join("<tr>" + "".join(f"<td>{html.escape(_cell(c))}</td>" for c in row) + "</tr>" for row in body)
    return (f"<p>{html.escape(other)}</p>" if other else "") + f'<div class="wide">{out}</tbody></table></div>'


def environment_table() -> pd.DataFrame:
    rows = [{"package": "python", "version": sys.version.split()[0]},
            {"package": "platform", "version": platform.platform()}]
    for p in PACKAGES:
        try:
            rows.append({"package": p, "version": metadata.version(p)})
        except metadata.PackageNotFoundError:
            rows.append({"package": p, "version": "not installed"})
    return pd.DataFrame(rows)


def provenance(repo_dir: str | Path = ".") -> dict[str, str]:
    """Where the numbers come from: git commit (and whether the tree had changes), the hash of
    environment.lock, the date (UTC) and the machine."""
    repo = Path(repo_dir)

    def git(*args) -> str:
        try:
            return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, timeout=30,
                                  check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    commit = git("rev-parse", "HEAD") or "unknown (not a git checkout)"
    # what DVC itself rewrites while the pipeline runs (dvc.lock, the outputs' .gitignore files) is not a change
    dirty = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":!dvc.lock", ":!**/.gitignore",
                ":!.gitignore")
    lock = repo / LOCK_FILE
    return {
        "git commit": commit + (" (with uncommitted changes)" if dirty else ""),
        "environment.lock sha256": hashlib.sha256(lock.read_bytes()).hexdigest() if lock.is_file() else "missing",
        "date (UTC)": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S"),
        "machine": f"{platform.node()}: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}",
    }


def _link(href: str, text: str) -> str:
    return f'<a href="{html.escape(href)}">{html.escape(text)}</a>'


def reproduce_one_number(results_dir: Path) -> str:
    """A worked example: the command that recomputes the Fig. 2 rates of one saved design, and what it gives."""
    ok = _finished_points(results_dir, "fig2")
    if ok is None:
        return ""
    row = ok.iloc[0]
    point = results_dir.name + "/fig2/" + str(row["point"])
    return ("<p>Every rate is recomputed from a saved design by the evaluator. For the Fig. 2 point "
            f"<code>{html.escape(str(row['label']))}</code> at D_m = {row['jammer_radius_m']:g} m:</p><pre>python -m "
            f"irs_lib evaluate {html.escape(point)}</pre><p>prints the metrics as JSON, among them "
            f"<code>rate_per_slot_worst_bps_hz</code> = {row['rate_per_slot_worst_bps_hz']:.6g} and "
            f"<code>rate_nominal_bps_hz</code> = {row['rate_nominal_bps_hz']:.6g} (this page's numbers); <code>python "
            f"-m irs_lib check {html.escape(point)}</code> checks every constraint.</p>")


def _rel(path: Path, base: Path) -> str:
    """path relative to the report's folder, with forward slashes (a link that resolves from the report)."""
    return Path(os.path.relpath(Path(path).resolve(), base)).as_posix()


def _margin(v: float) -> str:
    return f"{v:+.3g}"


def _outcome(c: Condition) -> str:
    """Whether a condition holds, and how sure that is: exact values, certified by the brackets, only
    within the brackets (the found values decide), or no certified bound on some side."""
    word = "holds" if c.holds else "fails"
    if c.decided is None:
        return f"{word}, no certified bound"
    if not c.bracketed:
        return f"{word}, exact"
    return f"{word}, certified" if c.decided else f"{word} within the bracket"


def _where(claim: Claim, x: float) -> str:
    """The axis value and the D_m of a point of a claim (``p_m = 40 dBm, D_m = 20 m``; for the b-bit phases'
    claims only ``b = 3 bits``, for the K jammers' ``K = 2 jammers``: their conditions name their D_m)."""
    sym, unit = AXIS_SYMBOL.get(claim.axis, ("", ""))
    if claim.axis in (BITS_AXIS, JAMMERS_AXIS):
        return f"{sym} = {x:g} {unit}"
    at = f"{sym} = {x:g}{' ' + unit if unit else ''}, " if sym else ""
    radius = (f"D_m = {claim.radius_m:g} m" if claim.radius_m is not None
              else f"D_m = {D_KNOWN:g} against {D_ROBUST:g} m")
    return at + radius


def _numbers(c: Condition) -> str:
    return c.describe() + (f" {c.unit}" if c.unit else "")


class ClaimLinks:
    """Where a claim's numbers live, as links relative to the report's folder: its figure's anchor, the
    executed notebook and, per point, the point's ``metrics.json`` and its line in the sweep summary."""

    def __init__(self, results_dir: Path, notebooks_dir: Path | None, base: Path):
        self.results_dir, self.notebooks_dir, self.base = results_dir, notebooks_dir, base
        self._lines: dict[str, dict[str, int]] = {}

    def summary_lines(self, sweep: str) -> dict[str, int]:
        """point name -> its line in results/<sweep>.csv (line 1 is the header)."""
        if sweep not in self._lines:
            csv = self.results_dir / f"{sweep}.csv"
            names = read_summary(csv)["point"].astype(str) if csv.is_file() else []
            self._lines[sweep] = {name: i + 2 for i, name in enumerate(names)}
        return self._lines[sweep]

    def links(self, claim: Claim, deciding: Tightest | None) -> str:
        sweep, figure = CLAIM_SOURCES.get(claim.claim_id[:1], ("", ""))
        out = []
        if figure:
            where = [f'<a href="#{figure_anchor(figure)}">figure</a>']
            if claim.claim_id[:1] in ("3", "4"):
                where.append(f'<a href="#{figure_anchor("claims_map")}">claims map</a>')
            nb = self.notebooks_dir / f"{figure}.ipynb" if self.notebooks_dir is not None else None
            if nb is not None and nb.is_file():
                where.append(_link(_rel(nb, self.base), "notebook"))
            out.append(" &middot; ".join(where))
        if deciding is not None and deciding.condition.points and sweep:
            pts = []
            for name in deciding.condition.points:
                metrics = self.results_dir / sweep / name / "metrics.json"
                pts.append(_link(_rel(metrics, self.base), name) if metrics.is_file()
                           else f"<code>{html.escape(name)}</code>")
            out.append("deciding points: " + ", ".join(pts))
            lines = [self.summary_lines(sweep).get(name) for name in deciding.condition.points]
            csv = self.results_dir / f"{sweep}.csv"
            if csv.is_file() and all(lines):
                out.append(f"{_link(_rel(csv, self.base), csv.name)} line{'s' if len(lines) > 1 else ''} "
                           + ", ".join(str(n) for n in lines))
        return "<br>".join(out) if out else DASH


PATTERN_NOTE = {CROSSOVER: "decided at the first point, and negated at the last", AT_TOP: "decided at the last point"}


def _claim_points_table(claim: Claim) -> str:
    """Every point and condition of a claim: axis value, condition, its two sides, margin, outcome."""
    sym, unit = AXIS_SYMBOL.get(claim.axis, ("point", ""))
    head = [f"{sym}{' (' + unit + ')' if unit else ''}", "condition", "numbers", "margin", "outcome"]
    rows = "".join(f"<tr><td>{x:g}</td><td>{html.escape(c.name)}</td><td>{html.escape(_numbers(c))}</td>"
                   f"<td>{_margin(c.margin)}{' ' + html.escape(c.unit) if c.unit else ''}</td>"
                   f"<td>{html.escape(_outcome(c))}</td></tr>" for x, conds in claim.points for c in conds)
    return ("<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr></thead><tbody>"
            + rows + "</tbody></table>")


def _claim_numbers(claim: Claim) -> str:
    """The cell of the numbers that decide a claim: the deciding condition's smallest margin and where it
    occurs, the other conditions' smallest margins, and every point folded out."""
    deciding = claim.deciding
    if deciding is None:
        return f"<p>{html.escape(claim.evidence)}</p>"

    def line(t: Tightest) -> str:
        c = t.condition
        return (f"{html.escape(c.name)}: margin <b>{_margin(c.margin)}{' ' + html.escape(c.unit) if c.unit else ''}"
                f"</b> at {html.escape(_where(claim, t.x))} ({html.escape(_numbers(c))}; {html.escape(_outcome(c))})")

    spec = CLAIM_BY_ID.get(claim.claim_id)
    note = (f"{html.escape(spec.at_point)}, {PATTERN_NOTE[spec.pattern]}. " if spec is not None
            and spec.pattern in PATTERN_NOTE else "")
    label = "smallest margin" if deciding.condition.holds else "fails by"
    out = [f'<p class="deciding">{note}{label}: {line(deciding)}</p>']
    others = [t for t in claim.tightest if t is not deciding and t.condition.name != deciding.condition.name]
    if others:
        out.append('<ul class="others">' + "".join(f"<li>{line(t)}</li>" for t in others) + "</ul>")
    n = sum(len(conds) for _, conds in claim.points)
    out.append(f"<details><summary>every point ({n} comparison{'s' if n != 1 else ''} at {len(claim.points)} "
               f"point{'s' if len(claim.points) != 1 else ''})</summary>{_claim_points_table(claim)}</details>")
    return "".join(out)


def claims_table(claims: list[Claim], links: ClaimLinks) -> str:
    """The claims as an HTML table, one row per claim with its anchor (``#claim-3d``): the paper's words,
    the numbers that decide it, the computed verdict (coloured) and where to look."""
    if not claims:
        return "<p>no results</p>"
    head = ["claim", "figure", "the paper says", "the numbers that decide it", "verdict", "where to look"]
    rows = []
    for c in claims:
        anchor = claim_anchor(c.claim_id)
        colour = VERDICT_COLOR.get(c.verdict, "")
        rows.append(f'<tr id="{anchor}"><td><a class="anchor" href="#{anchor}">{html.escape(c.claim_id)}</a></td>'
                    f"<td>{html.escape(c.figure)}</td><td>{html.escape(c.text)}</td>"
                    f'<td class="numbers">{_claim_numbers(c)}</td>'
                    f'<td class="verdict" style="background:{colour}">{html.escape(c.verdict)}</td>'
                    f'<td class="links">{links.links(c, c.deciding)}</td></tr>')
    return ('<div class="wide"><table class="claims"><thead><tr>' + "".join(f"<th>{h}</th>" for h in head)
            + "</tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>")


def _readable_assumptions(table: pd.DataFrame) -> pd.DataFrame:
    """The assumptions with a parameter left unset (null in the YAML) named as such: its reason says what applies."""
    if table.empty:
        return table
    return table.assign(value=["unset (null)" if v == "null" else v for v in table["value"]])


def _readable_ranges(ranges: pd.DataFrame) -> pd.DataFrame:
    """The claims map's holding ranges with words where a value is absent by design: a claim that compares
    the two radii has no single D_m, and a trajectory claim (stated by the paper at one p_m) no pattern."""
    if ranges.empty:
        return ranges
    return ranges.assign(
        jammer_radius_m=[f"{r:g}" if not pd.isna(r) else f"{D_KNOWN:g} against {D_ROBUST:g}"
                         for r in ranges["jammer_radius_m"]],
        as_paper=["stated at one p_m only" if v is None or pd.isna(v) else v for v in ranges["as_paper"]])


def claims_map_section(results_dir: Path) -> str:
    """Every claim over every regime point where it is defined (the claims map), where each holds, and
    for each claim that fails somewhere the mechanism computed from the numbers."""
    if not (results_dir / "fig3.csv").is_file():
        return ""
    cmap = claims_map_from_results(results_dir)
    if cmap.empty:
        return ""
    ranges = holding_ranges(cmap)
    why = mechanisms(cmap, context_from_results(results_dir))
    out = [_heading(3, "section-claims-map", "Over every regime (the claims map; figure: claims_map)"),
           "<p>Each claim is decided at every sweep point where it is defined: the Fig. 2 claims at every p_m of "
           "the Fig. 3 sweep (its trajectories), the Fig. 3 claims per p_m, the Fig. 4 claims per L. A comparison "
           "holds <i>certified</i> when one side's certified lower bound exceeds the other's found value, "
           "<i>within the bracket</i> when only the found values order them.</p>", _table(_readable_ranges(ranges))]
    if len(why):
        out += [_heading(3, "section-mechanisms", "Why a claim fails where it does (computed from the results)"),
                "<ul>" + "".join(f"<li>{html.escape(s)}</li>" for s in why["explanation"]) + "</ul>"]
    return "\n".join(out)


EXACT_SECTION = "section-exact-channel"
EXACT_TITLE = "Do the conclusions survive the exact channel?"


def exact_channel_section(results_dir: Path) -> str:
    """Every claim of the paper with its certified verdict under the far-field model (fig2-4) and under the exact
    spherical-wave channel (exact_fig2-4, the same claim functions), and where they differ the reason computed
    from the numbers (:mod:`irs_lib.analysis.model_comparison`). Empty without the exact sweeps."""
    table = compare_claims(results_dir)
    if table.empty:
        return ""
    head = ["claim", "the paper says", "far field (eq. 7-8)", "exact channel", "same verdict", "why it differs"]
    rows = []
    for _, r in table.iterrows():
        cells = [f'<td><a href="#{claim_anchor(r["claim"])}">{html.escape(r["claim"])}</a></td>',
                 f"<td>{html.escape(r['text'])}</td>"]
        for model in ("far_field", "exact"):
            v = r[model] or DASH
            cells.append(f'<td class="verdict verdict-{model}" style="background:{VERDICT_COLOR.get(v, "")}">'
                         f"{html.escape(v)}</td>")
        cells += [f"<td>{'yes' if r['same_verdict'] else 'no'}</td>",
                  f"<td>{html.escape(r['reason']) if r['reason'] else DASH}</td>"]
        rows.append(f'<tr id="exact-{html.escape(r["claim"])}">' + "".join(cells) + "</tr>")
    return "\n".join([
        _heading(2, EXACT_SECTION, EXACT_TITLE),
        "<p>Each claim decided twice, with the same claim functions: on the paper's far-field sweeps (fig2, fig3, "
        "fig4) and on the same axes designed and certified on the exact spherical-wave channel (exact_fig2, "
        "exact_fig3, exact_fig4: each element at its own distance, amplitude and phase; Algorithm 2 started from the "
        "far-field design; docs/model.md). "
        f"{html.escape(comparison_sentence(table))} Where the verdicts differ, the reason is built from the results: "
        "the comparison the model changes, each compared point's certified rate under both, and the reflection "
        "bounds of its deployment under both models.</p>",
        '<div class="wide"><table class="claims exact-channel"><thead><tr>' + "".join(f"<th>{h}</th>" for h in head)
        + "</tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>"])


PAIR_COLUMNS = ["scheme", "jammer_radius_m", "jammer_power_dbm", "n_elements", "reference", "ablation", "difference",
                "difference_low", "difference_high", "relative_difference", "verdict"]


def ablations_section(results_dir: Path) -> str:
    """The ablations of the paper's choices (:mod:`irs_lib.analysis.ablations`): per ablation a computed
    sentence, the paired points and, where it changes a claim's points, the claim decided again; the
    cascade trajectories' shift; the spherical-wave re-evaluation with every flagged design."""
    ab = ablations_from_results(results_dir)
    if all(p is None for p in ab.pairs.values()) and ab.channel_models is None:
        return ""
    out = [_heading(2, "section-ablations", "Ablations of the paper's choices (figure: ablations)"),
           "<p>Each ablation is a sweep of its own (<code>params/ablation_*.yaml</code>: a figure's file with one "
           "choice changed) compared point by point with the figure's design it changes; the rate is the per-slot "
           "worst case, with its certified lower bound where the evaluator certifies it. A row's verdict tests the "
           "relation in the section's title in the claims' vocabulary. docs/ablations.md explains each.</p>"]
    for a in ABLATIONS:
        pairs = ab.pairs.get(a.name)
        if pairs is None:
            continue
        out += [_heading(3, f"ablation-{a.name}", a.title),
                f"<p>{html.escape(ablation_sentence(pairs, a))} Columns: reference = {html.escape(a.reference_name)}, "
                f"ablation = {html.escape(a.ablation_name)}; verdict of &quot;{html.escape(a.ablation_name)} "
                f"{html.escape(a.expect)} {html.escape(a.reference_name)}&quot;; the true difference lies in "
                "[difference_low, difference_high] by the two designs' lower bounds.</p>"]
        out.append(_table(pairs[[c for c in PAIR_COLUMNS if c in pairs]]) if len(pairs) else "<p>no paired points</p>")
        claims = ab.claims.get(a.name)
        if claims is not None and len(claims):
            out += [f"<p>{html.escape(claims_sentence(claims, a))}</p>",
                    "<p>The paper's claims on these points, with each design (margin: the claim's tightest condition, "
                    "larger minus smaller side, over the axis; negative where it fails):</p>",
                    _table(claims[["claim", "design", "statement", "smallest_margin", "largest_margin"]])]
        if a.name == "cascade" and ab.shift is not None:
            out += ["<p>How far the trajectories move (horizontal distance slot by slot) and the share of slots within "
                    "10 m of the GN under each convention:</p>", _table(ab.shift)]
    if ab.channel_models is not None:
        pts = channel_model_points(ab.channel_models)
        out += [_heading(3, "section-channel-models",
                         "Model validity: every final design under the exact spherical-wave channel"),
                f"<p>{html.escape(channel_model_summary(ab.channel_models))} The designs are not recomputed: each is "
                "evaluated as it was designed (far field), under the channel with each element's own distance, "
                "amplitude and phase. Designs that differ by more than 5 % in some rate:</p>"]
        flagged = pts[pts["differs"] != ""] if len(pts) else pts
        out.append(_table(flagged) if len(flagged) else "<p>none</p>")
    return "\n".join(out)


def table_of_contents(body: str, claims: list[Claim]) -> str:
    """The table of contents of the page's body: every h2 and h3 with an anchor (in order, h3 under its
    h2), and under the claims' section a link to every claim's row."""
    items: list[tuple[str, str, list[str]]] = []
    for level, anchor, title in re.findall(r'<h([23]) id="([^"]+)">(.*?)</h\1>', body):
        link = f'<a href="#{anchor}">{title}</a>'
        if level == "2" or not items:
            items.append((anchor, link, []))
        else:
            items[-1][2].append(link)
    out = []
    for anchor, link, children in items:
        sub = "".join(f"<li>{c}</li>" for c in children)
        if anchor == "section-claims" and claims:
            sub = ('<li class="claims">' + "".join(f'<a href="#{claim_anchor(c.claim_id)}">{html.escape(c.claim_id)}'
                                                   "</a>" for c in claims) + "</li>" + sub)
        out.append(f"<li>{link}" + (f"<ol>{sub}</ol>" if sub else "") + "</li>")
    return '<nav id="toc"><b>Contents</b><ol>' + "".join(out) + "</ol></nav>"


def _figure(figures_dir: Path, name: str, caption: str, notebooks_dir: Path | None, base: Path) -> str:
    """One figure: its heading with the anchor ``#figure-<name>``, the SVG, and links to the PDF and the
    executed notebook."""
    links = []
    pdf = figures_dir / f"{name}.pdf"
    if pdf.is_file():
        links.append(f"PDF: {_link(_rel(pdf, base), pdf.name)}")
    if notebooks_dir is not None:
        nb = Path(notebooks_dir) / f"{name}.ipynb"
        links.append(f"executed notebook: {_link(_rel(nb, base), nb.name)}; source <code>notebooks/{name}.ipynb"
                     f"</code> (<code>make lab</code> to change it); regenerate with <code>dvc repro "
                     f"notebook@{name}</code>")
    text = html.escape(caption) + "." + (" " + "; ".join(links) + "." if links else "")
    return (f"<figure>{_heading(3, figure_anchor(name), caption)}{_figure_image(figures_dir, name, caption)}"
            f"<figcaption>{text}</figcaption></figure>")


def build_report(results_dir: str | Path, figures_dir: str | Path, params_dir: str | Path = "params",
                 deviations: str | Path = "DEVIATIONS.md", notebooks_dir: str | Path | None = None,
                 out_path: str | Path | None = None) -> str:
    """The report's HTML. Links (the executed notebooks, the PDFs, the result files) are relative to
    ``out_path``'s folder (the working directory when it is None)."""
    results_dir, figures_dir = Path(results_dir), Path(figures_dir)
    notebooks = Path(notebooks_dir) if notebooks_dir is not None else None
    base = Path(out_path).resolve().parent if out_path is not None else Path.cwd()
    claims = all_claims(results_dir)
    counts = pd.Series([c.verdict for c in claims]).value_counts().to_dict() if claims else {}
    extension = (" Claims Ba-Bb are not the paper's (it designs continuous phases only): they are decided the same way "
                 "on the b-bit phases' sweep." if any(c.claim_id.startswith("B") for c in claims) else "")
    if any(c.claim_id.startswith("J") for c in claims):
        extension += (" Claims Ja-Jb are not the paper's (it has one jammer): they are decided the same way on the "
                      "K jammers' sweep.")
    body = [
        _heading(2, "section-claims", "The paper's claims"),
        f"<p>Verdicts: {html.escape(', '.join(f'{k}: {v}' for k, v in counts.items()))}. Each row shows the "
        "comparison that decides the claim (the smallest margin, larger side minus smaller side as the claim needs "
        "them, negative where it fails) and where it occurs; the other comparisons' smallest margins below it; "
        f"every point folds out.{extension}</p>",
        claims_table(claims, ClaimLinks(results_dir, notebooks, base)),
        claims_map_section(results_dir),
        exact_channel_section(results_dir),
        _heading(2, "section-figures", "Figures"),
    ]
    body += [_figure(figures_dir, name, caption, notebooks, base) for name, caption in FIGURES]
    one = reproduce_one_number(results_dir)
    if one:
        body += [_heading(2, "section-reproduce", "Reproduce one number"), one]
    note = regime_note(results_dir)
    if note:
        body += [_heading(2, "section-regimes", "Noise- and jamming-limited regimes"), f"<p>{html.escape(note)}</p>"]
    if (results_dir / "robustness.csv").is_file():
        rb = read_summary(results_dir / "robustness.csv")
        cols = [c for c in ["label", "status", "rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz",
                            "rate_per_slot_worst_lower_bound_bps_hz",
                            "rate_static_worst_bps_hz", "rate_mc_mean_bps_hz", "rate_mc_p05_bps_hz"] if c in rb]
        body += [_heading(2, "section-robustness", "What robustness buys (D_m = 20 m)"), _table(rb[cols])]
    if (results_dir / MIN_DISTANCE_CSV).is_file():
        md = read_csv(results_dir / MIN_DISTANCE_CSV)
        if len(md):
            cols = [c for c in ["label", "min_irs_distance_m", "rate_per_slot_worst_bps_hz",
                                "rate_per_slot_worst_lower_bound_bps_hz",
                                "rate_static_worst_bps_hz"] if c in md]
            body += [_heading(3, "section-min-distance",
                              "Worst cases versus the minimum admissible jammer-IRS distance"), _table(md[cols])]
    body.append(ablations_section(results_dir))
    body += [_heading(2, "section-assumptions", "Assumptions (values the paper leaves open)"),
             _table(_readable_assumptions(assumptions_table(params_dir)))]
    rt = runs_table(results_dir)
    body += [_heading(2, "section-runs", "Runs: solver statuses, iterations, design-side against certified rates, "
                                         "wall time, SDR gap"),
             "<p>The design-side objective is the sampled search Algorithm 2 accepted its steps on (its own seed, on "
             "the system it designed for: D_m = 0 for the non-robust scheme); every rate reported elsewhere is the "
             "certified evaluator's, whose per-slot and static brackets are shown.</p>",
             _table(rt) if len(rt) else "<p>no runs</p>"]
    dev = Path(deviations)
    if dev.is_file():
        body += [_heading(2, "section-deviations", "Deviations from the printed paper"),
                 _md_table_to_html(dev.read_text())]
    body += [_heading(2, "section-environment", "Environment"), _table(environment_table())]
    body_html = "\n".join(body)
    head = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'><title>IRS-assisted UAV under jamming: "
        "reproduction report</title>",
        f"<style>{STYLE}</style></head><body>",
        "<h1>Robust trajectory and communication design in IRS-assisted UAV communication under jamming: reproduction "
        "report</h1>",
        "<p>Every number on this page was computed by the pipeline from the result files: rates are the certified "
        "evaluator's, recomputed from each final design (q, p, theta) with the true channel model. Unless an axis says "
        "otherwise the rate is the <b>per-slot worst-case</b> rate: for each slot the worst admissible jammer "
        "position, found by branch and bound and certified to within the stated tolerance (the lower bound beside "
        "it).</p>",
        '<div class="wide"><table class="provenance">'
        + "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                  for k, v in provenance(Path(params_dir).resolve().parent).items()) + "</table></div>",
        table_of_contents(body_html, claims),
    ]
    return "\n".join(head) + "\n" + body_html + "\n</body></html>"


def write_report(results_dir, figures_dir, out_path, params_dir="params", notebooks_dir=None) -> Path:
    """Write the report atomically to out_path."""
    return atomic.write_text(out_path, build_report(results_dir, figures_dir, params_dir, notebooks_dir=notebooks_dir,
                                                     out_path=out_path))
