"""``python -m benchmarks.soak``: consecutive solves on the smoke profile with random valid parameters.

Each solve draws (seeded) every parameter of :data:`SPACE` and, half the time, ``scenario.jammers`` (K = 1 to
:data:`JAMMERS_MAX`, :func:`_draw_jammers`) on the smoke profile, validates the draw with the
schema (:mod:`irs_lib.config.schema`; a draw it refuses, e.g. a hemisphere that reaches the flight height,
is drawn again and counted) and runs it as ``solve`` does: :func:`irs_lib.design.schemes.run_scheme`, then
:func:`irs_lib.io.run.write_run` (run.rrd included, unless ``--no-rrd``) into a temporary directory, all in
one process. Each
numeric parameter takes the low end of its range with probability 1/8 and the high end with 1/8, so the
edges of what the schema allows are hit many times; where the schema's upper end is a size that is not a
smoke-scale solve (64 x 64 elements, 10^5 samples, ...) the range stops at the smoke profile's own size,
and SPACE says so.

Checks, each a line of the section it writes: no crash (an exception out of a solve; a sub-problem that
Algorithm 2 absorbs is a ``degraded`` status, counted apart); no NaN in any result file (solution.npz
finite, every number in metrics.json finite and no null in it, the JSON writer turning NaN into null,
and history.csv free of NaN, except the entries that are NaN by definition where their quantity does not
exist for the run: METRICS_NULL_BY_DEFINITION, METRICS_NULL_WITHOUT_IRS, HISTORY_NAN_BY_DEFINITION); memory
flat: the median per-solve peak resident memory of the last 50 solves within 10 % of the first 50's
(:class:`irs_lib.pipeline.resources.PeakMemory`, reset per solve; the median, because the largest peak of
a window is that of the largest configuration drawn in it), with the largest peaks, the resident size and
the thread count after each solve beside it.

Bounded: ``--count`` solves (200) or ``--max-minutes`` (30), whichever comes first. The section
("## Soak ...") replaces an earlier soak section of ``reports/benchmarks.md`` and keeps the others;
``make bench`` keeps it when it rewrites the file. Not part of ``make test``. Exit status 1 when a check
fails.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from irs_lib.config.loading import load_params, params_from_dict
from irs_lib.config.schema import CASCADE_CONVENTIONS, P2_METHODS, SCHEMES
from irs_lib.core.errors import ConfigError
from irs_lib.design.schemes import run_scheme
from irs_lib.io import atomic
from irs_lib.io.run import HISTORY_FILE, write_run
from irs_lib.io.solution import METRICS_FILE, SOLUTION_FILE
from irs_lib.pipeline.resources import PeakMemory

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## Soak"
IRS_G, IRS_M = [201.0, 100.0, 5.0], [251.0, 50.0, 5.0]
# NaN (null in JSON) by definition, where the quantity does not exist for the run (irs_lib/design/ao.py):
# the SDR gap (and a discrete design's gap to the continuous relaxation) with no slot checked or no phase
# design; in history.csv the change of the start or a rejected
# iteration, P3's surrogate where P3 did not run, and P2's figures where no phase design was made
METRICS_NULL_BY_DEFINITION = ("sdr_gap_db_max", "discrete_gap_to_continuous_db")
METRICS_NULL_WITHOUT_IRS = ("far_field_validity",)
# one element has no aperture, so no Fraunhofer distance to measure a link's distance against
METRICS_NULL_WITHOUT_APERTURE = tuple(f"far_field_validity.links.{link}.distance_over_fraunhofer"
                                      for link in ("gn_irs", "jammer_center_irs", "uav_irs_closest"))
HISTORY_NAN_BY_DEFINITION = ("objective_change_bps_hz", "p3_surrogate_bps_hz", "p2_objective_bps_hz",
                             "p2_worst_sample_bps_hz", "trust_region_m")      # the last: null without a trust region
FLAT_WINDOW, FLAT_TOLERANCE = 50, 0.10
JAMMERS_MAX = 3        # scenario.jammers: K = 1..3 (the schema allows 8; K = 3 is the jammers figure's largest)

# (parameter path, kind, low, high, note): the ranges the schema allows, capped where noted at smoke scale
SPACE = [
    ("radio.jammer_power_dbm", "float", -150.0, 80.0, "schema's range"),
    ("radio.p_avg_dbm", "float", -60.0, 60.0, "schema's range"),
    ("radio.p_max_dbm", "float_above", "radio.p_avg_dbm", 60.0, "schema's range above p_avg_dbm"),
    ("radio.rho_db", "float", -100.0, 0.0, "schema's range"),
    ("radio.noise_psd_dbm_per_hz", "float", -220.0, -100.0, "schema's range"),
    ("scenario.jammer_radius_m", "float", 0.0, 90.0, "schema: >= 0; the hemisphere must stay below the 100 m flight"),
    ("scenario.irs.lx", "int", 1, 4, "schema: 1..64; smoke scale 1..4"),
    ("scenario.irs.lz", "int", 1, 4, "schema: 1..64; smoke scale 1..4"),
    ("scenario.cascade_convention", "choice", CASCADE_CONVENTIONS, None, "every value"),
    ("design.scheme", "choice", SCHEMES, None, "every scheme (no_irs: no IRS)"),
    ("design.p2_method", "choice", P2_METHODS, None, "every method"),
    ("design.initial_trajectory", "choice", ("straight_line", "via_gn"), None, "every value"),
    ("design.phase_bits", "int_or_none", 1, 8, "schema: null (continuous) or 1..8"),
    ("design.jammer_samples", "int", 1, 40, "schema: 1..10^5; smoke scale 1..40"),
    ("design.mu1", "float", 1e-6, 1.0, "schema: (0, 1]"),
    ("design.mu2", "float", 1e-6, 1.0, "schema: (0, 1]"),
    ("design.max_ao_iterations", "int", 1, 4, "schema: 1..1000; smoke scale 1..4"),
    ("design.max_alpha_iterations", "int", 1, 10, "schema: 1..1000; smoke scale 1..10"),
    ("design.max_sca_iterations", "int", 1, 3, "schema: 1..100; smoke scale 1..3"),
    ("design.n_randomisations", "int", 0, 10, "schema: 0..10^5; smoke scale 0..10"),
    ("design.sdr_check_slots", "int", 0, 2, "schema: 0..10^5; smoke scale 0..2"),
    ("design.trust_region_m", "float_or_none", 0.5, 100.0, "schema: > 0 or null; from its minimum 0.5 m"),
    ("design.seed", "int", 0, 2**32 - 1, "schema's range"),
    ("design.acceptance_seed", "int", 0, 2**32 - 1, "schema's range"),
    ("evaluation.jammer_irs_min_distance_m", "float", 0.0, 5.0, "schema: 0..100; the region must stay sampleable"),
    ("evaluation.volume_samples", "int", 1, 300, "schema: 1..10^6; smoke scale 1..300"),
    ("evaluation.surface_samples", "int", 0, 100, "schema: 0..10^6; smoke scale 0..100"),
    ("evaluation.mc_samples", "int", 1, 200, "schema: 1..10^6; smoke scale 1..200"),
    ("evaluation.refine_candidates", "int", 1, 2, "schema: 1..1000; smoke scale 1..2"),
    ("evaluation.refine_iterations", "int", 0, 15, "schema: 0..10^4; smoke scale 0..15"),
    ("evaluation.seed", "int", 0, 2**32 - 1, "schema's range"),
    ("evaluation.certify_tolerance_bps_hz", "float", 1e-3, 1.0, "schema: (0, 1]; from the default 1e-3"),
]


def _set(d: dict, path: str, value) -> None:
    *head, last = path.split(".")
    for k in head:
        d = d[k]
    d[last] = value


def _get(d: dict, path: str):
    for k in path.split("."):
        d = d[k]
    return d


def draw(base: dict, rng: np.random.Generator, name: str) -> tuple[dict, dict[str, str]]:
    """One random parameter mapping on ``base`` (not yet validated) and which parameters sit at an edge."""
    d = json.loads(json.dumps(base))
    d["name"] = name
    d["scenario"]["irs"] = d["scenario"]["irs"] or {"lx": 1, "lz": 1}
    d["scenario"]["irs"]["position_m"] = list(IRS_G if rng.random() < 0.5 else IRS_M)
    d["scenario"]["irs"]["n_elements"] = None
    edges = {}
    for path, kind, low, high, _ in SPACE:
        if kind == "choice":
            _set(d, path, low[int(rng.integers(len(low)))])
            continue
        if kind.endswith("_or_none") and rng.random() < 0.25:
            _set(d, path, None)
            edges[path] = "null"
            continue
        lo = _get(d, low) if kind == "float_above" else low
        u = rng.random()
        if u < 1 / 8:
            value, edges[path] = lo, "low"
        elif u < 2 / 8:
            value, edges[path] = high, "high"
        elif kind.startswith("int"):
            value = int(rng.integers(lo, high, endpoint=True))
        else:
            value = float(rng.uniform(lo, high))
        _set(d, path, value)
    if d["design"]["scheme"] == "no_irs":
        d["scenario"]["irs"] = None
    d["scenario"]["jammers"] = _draw_jammers(d, rng)
    return d, edges


def _draw_jammers(d: dict, rng: np.random.Generator) -> list | None:
    """``scenario.jammers``: absent (one jammer, the single keys) half the time, else K = 1..3 jammers, the first
    the single keys' (the schema requires it), the others anywhere in the paper's 400 m x 200 m area with radius
    0..30 m and power -150..80 dBm (the schema's range), each at an edge of its range with probability 1/4."""
    if rng.random() < 0.5:
        return None
    first = {"center_m": list(d["scenario"]["jammer_center_m"]), "radius_m": d["scenario"]["jammer_radius_m"],
             "power_dbm": d["radio"]["jammer_power_dbm"]}
    out = [first]
    for _ in range(int(rng.integers(0, JAMMERS_MAX - 1, endpoint=True))):
        radius = 0.0 if rng.random() < 0.125 else 30.0 if rng.random() < 0.125 else float(rng.uniform(0.0, 30.0))
        power = -150.0 if rng.random() < 0.125 else 80.0 if rng.random() < 0.125 else float(rng.uniform(-150.0, 80.0))
        out.append({"center_m": [float(rng.uniform(0.0, 400.0)), float(rng.uniform(0.0, 200.0)), 0.0],
                    "radius_m": radius, "power_dbm": power})
    return out


def nan_findings(folder: Path, has_irs: bool, n_elements: int = 0) -> list[str]:
    """Where a result file of a run holds a NaN (or a null standing for one): empty when clean."""
    allowed = (METRICS_NULL_BY_DEFINITION + (() if has_irs else METRICS_NULL_WITHOUT_IRS)
               + (METRICS_NULL_WITHOUT_APERTURE if n_elements == 1 else ()))
    out = []
    with np.load(folder / SOLUTION_FILE) as z:
        out += [f"{SOLUTION_FILE}:{k}" for k in z.files if not np.all(np.isfinite(z[k]))]

    def walk(obj, where):
        if obj is None and where in allowed:
            return
        if obj is None or (isinstance(obj, float) and not math.isfinite(obj)):
            out.append(f"{METRICS_FILE}:{where}")
        elif isinstance(obj, dict):
            for k, v in obj.items():
                walk(v, f"{where}.{k}" if where else k)
        elif isinstance(obj, list):
            for i, v in enumerate(obj):
                walk(v, f"{where}[{i}]")

    walk(json.loads((folder / METRICS_FILE).read_text()), "")
    hist = pd.read_csv(folder / HISTORY_FILE)
    for c in hist.columns:
        if c not in HISTORY_NAN_BY_DEFINITION and hist[c].dtype.kind == "f" and hist[c].isna().any():
            out.append(f"{HISTORY_FILE}:{c}")
    return out


def _status(field: str) -> float:
    m = re.search(rf"^{field}:\s+(\d+)", Path("/proc/self/status").read_text(), re.MULTILINE)
    return int(m.group(1)) if m else float("nan")


def soak(count: int, max_minutes: float, seed: int, rrd: bool = True) -> dict:
    """Run the soak; returns its figures (the solves' rows under ``rows``)."""
    base = load_params(ROOT / "params" / "smoke.yaml").model_dump(mode="json")
    rng = np.random.default_rng(seed)
    rows, refused, t_start = [], 0, time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="irs_lib-soak-") as tmp:
        for i in range(count):
            if time.perf_counter() - t_start > 60 * max_minutes:
                break
            for _ in range(100):
                d, edges = draw(base, rng, f"soak{i}")
                try:
                    params = params_from_dict(d)
                    break
                except ConfigError:
                    refused += 1
            else:
                raise RuntimeError("100 draws in a row refused by the schema: SPACE is wrong")
            row = {"solve": i, "scheme": params.design.scheme, "p2_method": params.design.p2_method,
                   "L": 0 if params.scenario.irs is None else params.scenario.irs.lx * params.scenario.irs.lz,
                   "K": len(params.scenario.jammers or [None]), "edges": edges}
            peak = PeakMemory().start()
            t0 = time.perf_counter()
            folder = Path(tmp) / f"run{i}"
            try:
                run = run_scheme(params, progress=False)
                write_run(folder, run, time.perf_counter() - t0, rrd=rrd, resources=peak.record)
                has_irs = params.scenario.irs is not None
                row.update(status=run.result.status, nan=nan_findings(folder, has_irs, row["L"]), crash="")
            except Exception as exc:  # noqa: BLE001 - a crash is what the soak looks for: recorded, not raised
                row.update(status="crash", nan=[], crash=f"{type(exc).__name__}: {exc}",
                           traceback=traceback.format_exc(), params=d)
            row.update(wall_s=time.perf_counter() - t0, peak_rss_gb=peak.gb(), rss_after_gb=_status("VmRSS") / 2**20,
                       threads_after=_status("Threads"))
            shutil.rmtree(folder, ignore_errors=True)
            rows.append(row)
            found = (" CRASH " + row["crash"] if row["crash"] else "") + (f" NaN {row['nan']}" if row["nan"] else "")
            print(f"solve {i}: {row['scheme']} {row['p2_method']} L={row['L']} K={row['K']} {row['status']} "
                  f"{row['wall_s']:.1f} s, peak {row['peak_rss_gb']:.3f} GB{found}", flush=True)
    return {"seed": seed, "requested": count, "max_minutes": max_minutes, "rows": rows, "refused_draws": refused,
            "wall_s": time.perf_counter() - t_start, "rrd": rrd}


def verdicts(figures: dict) -> dict:
    """The three checks and the figures they rest on."""
    rows = figures["rows"]
    window = min(FLAT_WINDOW, len(rows) // 2)

    def stat(f, key, part):
        return float(f([r[key] for r in part])) if part else float("nan")

    first, last = rows[:window] if window else [], rows[-window:] if window else []
    out = {"crashes": [r for r in rows if r["crash"]], "nan": [r for r in rows if r["nan"]], "window": window}
    for name, part in (("first", first), ("last", last)):
        out[f"peak_median_{name}_gb"] = stat(np.median, "peak_rss_gb", part)
        out[f"peak_max_{name}_gb"] = stat(np.max, "peak_rss_gb", part)
        out[f"rss_after_{name}_gb"] = stat(np.mean, "rss_after_gb", part)
        out[f"threads_after_{name}"] = stat(np.max, "threads_after", part)
    # the median of the per-solve peaks: the largest one is the largest configuration drawn in the window
    out["flat"] = bool(window) and out["peak_median_last_gb"] <= out["peak_median_first_gb"] * (1 + FLAT_TOLERANCE)
    return out


def section(figures: dict, v: dict) -> str:
    """The markdown section written to reports/benchmarks.md."""
    rows = figures["rows"]
    n = len(rows)
    statuses = pd.Series([r["status"] for r in rows]).value_counts().to_dict()
    edge_hits = {path: sum(path in r["edges"] for r in rows) for path, kind, *_ in SPACE if kind != "choice"}
    walls = np.array([r["wall_s"] for r in rows])
    stopped = "" if n == figures["requested"] else (f" (stopped by --max-minutes {figures['max_minutes']:g} "
                                                    f"after {n} of {figures['requested']})")
    lines = [
        f"{SECTION}: {n} consecutive smoke-profile solves with random valid parameters{stopped}", "",
        f"`python -m benchmarks.soak --count {figures['requested']} --max-minutes {figures['max_minutes']:g} "
        f"--seed {figures['seed']}{'' if figures['rrd'] else ' --no-rrd'}`: {figures['wall_s'] / 60:.1f} min in one "
        "process; "
        f"{figures['refused_draws']} draws refused by the schema and drawn again; statuses {statuses}; "
        f"wall per solve median {np.median(walls):.2f} s, max {walls.max():.2f} s.", "",
        f"- crashes (an exception out of a solve): {len(v['crashes'])}"
        + "".join(f"; solve {r['solve']}: {r['crash']}" for r in v["crashes"][:5]),
        f"- result files with a NaN: {len(v['nan'])}"
        + "".join(f"; solve {r['solve']}: {', '.join(r['nan'][:3])}" for r in v["nan"][:5]),
        f"- memory: median per-solve peak {v['peak_median_first_gb']:.3f} GB over the first {v['window']} solves, "
        f"{v['peak_median_last_gb']:.3f} GB over the last {v['window']} "
        f"({(v['peak_median_last_gb'] / v['peak_median_first_gb'] - 1) * 100:+.1f} %; flat within "
        f"{FLAT_TOLERANCE:.0%}: {'yes' if v['flat'] else 'NO'}); largest peak {v['peak_max_first_gb']:.3f} and "
        f"{v['peak_max_last_gb']:.3f} GB; resident size after a solve, mean {v['rss_after_first_gb']:.3f} and "
        f"{v['rss_after_last_gb']:.3f} GB; threads after a solve, at most {v['threads_after_first']:.0f} and "
        f"{v['threads_after_last']:.0f}",
        "- solves by number of jammers K (scenario.jammers): "
        + ", ".join(f"K = {k}: {n}" for k, n in sorted(pd.Series([r["K"] for r in rows]).value_counts().items())),
        "- solves with a parameter at an edge of its range (low, high or null), by parameter: "
        + ", ".join(f"`{p}` {k}" for p, k in edge_hits.items()),
        "",
    ]
    return "\n".join(lines)


def soak_section(text: str) -> str:
    """The soak section of ``text`` (a benchmarks.md), or ""."""
    return next((p for p in re.split(r"(?m)^(?=## )", text) if p.startswith(SECTION)), "")


def replace_section(text: str, new: str) -> str:
    """``text`` (a benchmarks.md) with its soak section replaced by ``new``, or ``new`` appended."""
    parts = re.split(r"(?m)^(?=## )", text)
    kept = [p for p in parts if not p.startswith(SECTION)]
    body = "".join(kept).rstrip("\n")
    return (body + "\n\n" if body else "") + new


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.soak", description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=200, help="solves (default 200)")
    parser.add_argument("--max-minutes", type=float, default=30.0, help="stop starting solves after this (default 30)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the parameter draws")
    parser.add_argument("--out", default=str(ROOT / "reports" / "benchmarks.md"))
    parser.add_argument("--json", default=None, help="also write every solve's figures to this JSON file")
    parser.add_argument("--no-rrd", action="store_true", help="write no recordings (to tell their memory apart)")
    args = parser.parse_args(argv)
    if args.count < 1 or not args.max_minutes > 0:
        parser.error("--count must be >= 1 and --max-minutes > 0")
    threadpool_limits(1)
    figures = soak(args.count, args.max_minutes, args.seed, rrd=not args.no_rrd)
    v = verdicts(figures)
    text = section(figures, v)
    print(text)
    out = Path(args.out)
    atomic.write_text(out, replace_section(out.read_text() if out.is_file() else "", text))
    if args.json:
        atomic.write_json(args.json, {**figures, "verdicts": {k: v[k] for k in v if k not in ("crashes", "nan")}})
    print(f"-> {out}")
    return 0 if not v["crashes"] and not v["nan"] and v["flat"] else 1


if __name__ == "__main__":
    sys.exit(main())
