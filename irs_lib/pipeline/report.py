"""The report: one self-contained HTML page (figures embedded) written from the result files.

Sections: the paper's claims with the numbers that decide them and computed verdicts
(:mod:`irs_lib.analysis.claims`), the figures, where the noise- and jamming-limited regimes lie, what
robustness buys, the assumptions table (generated from ``params/``), per-run solver statuses,
iterations, wall times and SDR gaps, the deviations from the printed paper, and the environment.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import os
import platform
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
    search_excess,
)
from irs_lib.analysis.claims import all_claims
from irs_lib.analysis.claims_map import claims_map_from_results, holding_ranges
from irs_lib.analysis.mechanisms import (
    above_gn_m,
    context_from_results,
    jamming_noise_crossover_dbm,
    mechanisms,
)
from irs_lib.analysis.vocabulary import VERDICT_COLOR
from irs_lib.config.loading import load_params
from irs_lib.core.units import w_to_dbm
from irs_lib.io import atomic
from irs_lib.io.results import read_csv, read_json, read_point, read_summary

FIGURES = [
    ("fig2_trajectories", "Fig. 2: UAV trajectories (D_m = 0 left, D_m = 20 m right)"),
    ("fig3_rate_vs_pm", "Fig. 3: rate versus the jammer power p_m"),
    ("fig4_rate_vs_L", "Fig. 4: rate versus the number of IRS elements L"),
    ("convergence", "Convergence of Algorithm 2 (Fig. 2 runs)"),
    ("robustness", "What robustness buys, and how the worst case moves with the admissible region"),
    ("claims_map", "The paper's claims over every regime point: verdict per claim and p_m (Fig. 2, 3 claims) or L "
                   "(Fig. 4)"),
    ("ablations", "Ablations of the paper's choices: max-min phases, robustness along p_m, the cascade convention, the "
                  "spherical-wave channel"),
]
SWEEPS = ["fig2", "fig3", "fig4", "robustness"] + [a.sweep for a in ABLATIONS]
MIN_DISTANCE_CSV = "robustness/min_distance.csv"     # under the results folder (written by the robustness sweep)
LOCK_FILE = "environment.lock"
PACKAGES = ["numpy", "scipy", "cvxpy", "clarabel", "scs", "pandas", "matplotlib", "pydantic", "papermill", "dvc",
            "rerun-sdk", "dask", "distributed"]


def _table(df: pd.DataFrame, cls: str = "") -> str:
    return df.to_html(index=False, escape=True, classes=cls, float_format=lambda v: f"{v:.4g}", na_rep="")


def _img(path: Path, alt: str) -> str:
    if not path.is_file():
        return f'<p class="missing">missing figure: {html.escape(str(path))}</p>'
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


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
    beside the reported per-slot worst rate (certified, or for the physical cascade convention the
    sampled search's: column evaluator) and their difference, the certified brackets, wall time,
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
    out += "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in body)
    return (f"<p>{html.escape(other)}</p>" if other else "") + out + "</tbody></table>"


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
    out = ["<h3>Over every regime (the claims map; figure: claims_map)</h3>",
           "<p>Each claim is decided at every sweep point where it is defined: the Fig. 2 claims at every p_m of "
           "the Fig. 3 sweep (its trajectories), the Fig. 3 claims per p_m, the Fig. 4 claims per L. A comparison "
           "holds <i>certified</i> when one side's certified lower bound exceeds the other's found value, "
           "<i>within the bracket</i> when only the found values order them.</p>", _table(ranges)]
    if len(why):
        out += ["<h3>Why a claim fails where it does (computed from the results)</h3>",
                "<ul>" + "".join(f"<li>{html.escape(s)}</li>" for s in why["explanation"]) + "</ul>"]
    return "\n".join(out)


PAIR_COLUMNS = ["scheme", "jammer_radius_m", "jammer_power_dbm", "n_elements", "reference", "ablation", "difference",
                "difference_low", "difference_high", "relative_difference", "verdict"]


def ablations_section(results_dir: Path) -> str:
    """The ablations of the paper's choices (:mod:`irs_lib.analysis.ablations`): per ablation a computed
    sentence, the paired points and, where it changes a claim's points, the claim decided again; the
    cascade trajectories' shift; the spherical-wave re-evaluation with every flagged design."""
    ab = ablations_from_results(results_dir)
    if all(p is None for p in ab.pairs.values()) and ab.channel_models is None:
        return ""
    out = ["<h2>Ablations of the paper's choices (figure: ablations)</h2>",
           "<p>Each ablation is a sweep of its own (<code>params/ablation_*.yaml</code>: a figure's file with one "
           "choice changed) compared point by point with the figure's design it changes; the rate is the per-slot "
           "worst case, with its certified lower bound where the evaluator certifies it. A row's verdict tests the "
           "relation in the section's title in the claims' vocabulary. docs/ablations.md explains each.</p>"]
    for a in ABLATIONS:
        pairs = ab.pairs.get(a.name)
        if pairs is None:
            continue
        out += [f"<h3>{html.escape(a.title)}</h3>",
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
        if a.name == "cascade":
            excess = search_excess(ab.channel_models)[0] if ab.channel_models is not None else float("nan")
            out.append("<p>The physical designs' worst cases come from the sampled search (the branch and bound is "
                       "derived for the paper's convention); their lower bound is that evaluator's coarse one (the sum "
                       "of the path amplitudes), so no verdict here is certified"
                       + (f"; on the figures' far-field designs the same search finds worst cases at most {excess:.4f} "
                          "bit/s/Hz above the certified ones" if excess == excess else "") + ".</p>")
        if a.name == "cascade" and ab.shift is not None:
            out += ["<p>How far the trajectories move (horizontal distance slot by slot) and the share of slots within "
                    "10 m of the GN under each convention:</p>", _table(ab.shift)]
    if ab.channel_models is not None:
        pts = channel_model_points(ab.channel_models)
        out += ["<h3>Model validity: every final design under the exact spherical-wave channel</h3>",
                f"<p>{html.escape(channel_model_summary(ab.channel_models))} The designs are not recomputed: each is "
                "evaluated as it was designed (far field), under the channel with each element's own distance, "
                "amplitude and phase. Designs that differ by more than 5 % in some rate:</p>"]
        flagged = pts[pts["differs"] != ""] if len(pts) else pts
        out.append(_table(flagged) if len(flagged) else "<p>none</p>")
    return "\n".join(out)


def build_report(results_dir: str | Path, figures_dir: str | Path, params_dir: str | Path = "params",
                 deviations: str | Path = "DEVIATIONS.md", notebooks_dir: str | Path | None = None,
                 out_path: str | Path | None = None) -> str:
    """The report's HTML. Links to the executed notebooks are relative to ``out_path``'s folder."""
    results_dir, figures_dir = Path(results_dir), Path(figures_dir)
    base = Path(out_path).resolve().parent if out_path is not None else Path.cwd()
    claims = all_claims(results_dir)
    ct = pd.DataFrame([{"claim": c.claim_id, "figure": c.figure, "the paper says": c.text, "our numbers": c.evidence,
                        "verdict": c.verdict} for c in claims])
    claims_html = _table(ct, "claims") if len(ct) else "<p>no results</p>"
    for v, col in VERDICT_COLOR.items():
        claims_html = claims_html.replace(f"<td>{v}</td>", f'<td class="verdict" style="background:{col}">{v}</td>')
    counts = ct["verdict"].value_counts().to_dict() if len(ct) else {}
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>IRS-assisted UAV under jamming: reproduction "
        "report</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.85em;margin:1em 0}"
        "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}th{background:#eee;text-align:left}"
        "img{max-width:100%;border:1px solid #ddd}figure{margin:1.5em 0}.missing{color:#b00}</style></head><body>",
        "<h1>Robust trajectory and communication design in IRS-assisted UAV communication under jamming: reproduction "
        "report</h1>",
        "<p>Every number on this page was computed by the pipeline from the result files: rates are the certified "
        "evaluator's, recomputed from each final design (q, p, theta) with the true channel model. Unless an axis says "
        "otherwise the rate is the <b>per-slot worst-case</b> rate: for each slot the worst admissible jammer "
        "position, found by branch and bound and certified to within the stated tolerance (the lower bound beside "
        "it).</p>",
        "<table class='provenance'>" + "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                                               for k, v in provenance(Path(params_dir).resolve().parent).items())
        + "</table>",
        "<h2>The paper's claims</h2>",
        f"<p>Verdicts: {html.escape(', '.join(f'{k}: {v}' for k, v in counts.items()))}.</p>",
        claims_html,
        claims_map_section(results_dir),
        "<h2>Figures</h2>",
    ]
    for name, caption in FIGURES:
        links = ""
        if notebooks_dir is not None:
            nb = Path(notebooks_dir) / f"{name}.ipynb"
            links = (f" Executed notebook: {_link(os.path.relpath(nb.resolve(), base), nb.name)}; source "
                     f"<code>notebooks/{name}.ipynb</code> (<code>make lab</code> to change it); regenerate with "
                     f"<code>dvc repro notebook@{name}</code>.")
        parts.append(f"<figure>{_img(figures_dir / f'{name}.png', caption)}<figcaption>{html.escape(caption)}.{links}"
                     "</figcaption></figure>")
    one = reproduce_one_number(results_dir)
    if one:
        parts += ["<h2>Reproduce one number</h2>", one]
    note = regime_note(results_dir)
    if note:
        parts += ["<h2>Noise- and jamming-limited regimes</h2>", f"<p>{html.escape(note)}</p>"]
    if (results_dir / "robustness.csv").is_file():
        rb = read_summary(results_dir / "robustness.csv")
        cols = [c for c in ["label", "status", "rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz",
                            "rate_per_slot_worst_lower_bound_bps_hz",
                            "rate_static_worst_bps_hz", "rate_mc_mean_bps_hz", "rate_mc_p05_bps_hz"] if c in rb]
        parts += ["<h2>What robustness buys (D_m = 20 m)</h2>", _table(rb[cols])]
    if (results_dir / MIN_DISTANCE_CSV).is_file():
        md = read_csv(results_dir / MIN_DISTANCE_CSV)
        if len(md):
            cols = [c for c in ["label", "min_irs_distance_m", "rate_per_slot_worst_bps_hz",
                                "rate_per_slot_worst_lower_bound_bps_hz",
                                "rate_static_worst_bps_hz"] if c in md]
            parts += ["<h3>Worst cases versus the minimum admissible jammer-IRS distance</h3>", _table(md[cols])]
    parts.append(ablations_section(results_dir))
    parts += ["<h2>Assumptions (values the paper leaves open)</h2>", _table(assumptions_table(params_dir))]
    rt = runs_table(results_dir)
    parts += ["<h2>Runs: solver statuses, iterations, design-side against certified rates, wall time, SDR gap</h2>",
              "<p>The design-side objective is the sampled search Algorithm 2 accepted its steps on (its own seed, on "
              "the system it designed for: D_m = 0 for the non-robust scheme); every rate reported elsewhere is the "
              "certified evaluator's, whose per-slot and static brackets are shown.</p>",
              _table(rt) if len(rt) else "<p>no runs</p>"]
    dev = Path(deviations)
    if dev.is_file():
        parts += ["<h2>Deviations from the printed paper</h2>", _md_table_to_html(dev.read_text())]
    parts += ["<h2>Environment</h2>", _table(environment_table()), "</body></html>"]
    return "\n".join(parts)


def write_report(results_dir, figures_dir, out_path, params_dir="params", notebooks_dir=None) -> Path:
    """Write the report atomically to out_path."""
    return atomic.write_text(out_path, build_report(results_dir, figures_dir, params_dir, notebooks_dir=notebooks_dir,
                                                     out_path=out_path))
