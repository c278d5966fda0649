"""Time the certified worst case (irs_lib.evaluation.certify) on real designs of both deployments.

``make bench`` runs :func:`bench_certified_evaluation` (section ``certify``): it designs IRS-G and IRS-M
at the paper's settings (N = 100, L = 100, D_m = 20 m) and times the reported evaluation, whose worst
cases are certified to 1e-3 bit/s/Hz, on one core. Standalone, on saved designs:
``python -m benchmarks.bench_certify --irsg DIR --irsm DIR [--tol 1e-3] [--repeat 1]`` (DIR from
``python -m irs_lib solve params/paper.yaml --out DIR --no-rrd``, with
``--set "scenario.irs.position_m=[251,50,5]"`` for IRS-M).

``make bench`` also runs :func:`bench_channel_models` (section ``certify_models``): the same designs (and
IRS-M with the max-min phases, ``design.p2_method = maxmin``) certified under the far-field and under the
exact channel, each on its own region, side by side with the ratio of their times and box counts.
Standalone: ``python -m benchmarks.bench_certify --models DIR [DIR ...]``.

``python -m benchmarks.bench_certify --curvature [--boxes 200]`` measures how close the curvature
bound M_g of the Taylor bound comes to the true sup |g''| over a box (:func:`curvature_ratios`;
docs/certified_worst_case.md, section 5).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.certify import CertifySettings, certify_worst_case
from irs_lib.evaluation.certify.far_field import FarFieldGain
from irs_lib.io.solution import load_solution
from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.gains import channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from tests.evaluation.certify.cases import random_box

ROOT = Path(__file__).resolve().parents[1]
DEPLOYMENTS = {"IRS-G (201,100,5)": [201.0, 100.0, 5.0], "IRS-M (251,50,5)": [251.0, 50.0, 5.0]}
FD_MIN_STEP_M = 1e-4     # finite-difference step floor: the rounding of g (~1e-12 relative) stays < 1e-3 of g''


def certify_timing(label: str, sol, system, tol: float, repeat: int = 1) -> dict:
    """Best-of-`repeat` wall and CPU seconds of certify_worst_case on one design, with its boxes and brackets."""
    g0 = signal_gain(system, sol.uav_m, sol.theta)
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        cert = certify_worst_case(system, sol.uav_m, sol.theta, sol.p_w, g0, CertifySettings(tolerance_bps_hz=tol))
        best, best_cpu = min(best, time.perf_counter() - t0), min(best_cpu, time.process_time() - c0)
    ps, st = cert.per_slot, cert.static
    return {"design": label, "N": system.n_slots, "L": system.n_elements, "tolerance": tol, "wall (s)": best,
            "CPU (s)": best_cpu,
            "per-slot worst": ps.mean_worst_rate_bps_hz, "per-slot lower bound": ps.mean_rate_lower_bound_bps_hz,
            "max slot bracket": float(ps.bracket_bps_hz.max()), "per-slot boxes": int(ps.boxes_explored.sum()),
            "static worst": st.worst_rate_bps_hz, "static bracket": st.bracket_bps_hz,
            "static boxes": st.boxes_explored,
            "converged": bool(ps.converged and st.converged)}


def bench_certified_evaluation(tol: float = 1e-3) -> pd.DataFrame:
    """Design both deployments at paper settings, then time their certification (targets: 10 s IRS-G, 30 s IRS-M)."""
    rows = []
    for label, irs in DEPLOYMENTS.items():
        params = load_params(ROOT / "params" / "paper.yaml", [f"scenario.irs.position_m={irs}"])
        run = run_scheme(params)
        rows.append(certify_timing(label, run.result.solution, resolve(params), tol))
    return pd.DataFrame(rows)


MODEL_DESIGNS = {"IRS-G (201,100,5)": ([201.0, 100.0, 5.0], "bcd"), "IRS-M (251,50,5)": ([251.0, 50.0, 5.0], "bcd"),
                 "IRS-M (251,50,5) max-min": ([251.0, 50.0, 5.0], "maxmin")}


def model_timing(label: str, sol, system, tol: float = 1e-3) -> dict:
    """One design certified (certify_worst_case, per slot and static) under the far-field and under the exact
    channel, each on its own admissible region: CPU seconds, boxes, the per-slot and static worst rates and
    the exact/far-field ratios of time and boxes."""
    row = {"design": label}
    for name in ("far_field", "exact"):
        s = with_channel_model(system, name)
        g0 = signal_gain(s, sol.uav_m, sol.theta)
        c0 = time.process_time()
        cert = certify_worst_case(s, sol.uav_m, sol.theta, sol.p_w, g0, CertifySettings(tolerance_bps_hz=tol))
        row[f"{name} CPU (s)"] = time.process_time() - c0
        row[f"{name} boxes"] = int(cert.per_slot.boxes_explored.sum() + cert.static.boxes_explored)
        row[f"{name} per-slot worst"] = cert.per_slot.mean_worst_rate_bps_hz
        row[f"{name} static worst"] = cert.static.worst_rate_bps_hz
        row[f"{name} converged"] = bool(cert.per_slot.converged and cert.static.converged)
    row["time ratio exact/far"] = row["exact CPU (s)"] / row["far_field CPU (s)"]
    row["box ratio exact/far"] = row["exact boxes"] / row["far_field boxes"]
    return row


def bench_channel_models(tol: float = 1e-3) -> pd.DataFrame:
    """Design IRS-G, IRS-M and IRS-M with max-min phases at the paper's settings (far field, the paper's
    convention) and certify each design under both channel models (:func:`model_timing`), one core."""
    rows = []
    for label, (irs, method) in MODEL_DESIGNS.items():
        params = load_params(ROOT / "params" / "paper.yaml", [f"scenario.irs.position_m={irs}",
                                                              f"design.p2_method={method}"])
        run = run_scheme(params)
        rows.append(model_timing(label, run.result.solution, resolve(params), tol))
    return pd.DataFrame(rows)


def curvature_ratios(system, rng, n_boxes: int = 200, n_lines: int = 32, n_grid: int = 2001,
                     n_slots: int = 4) -> np.ndarray:
    """sup |d^2 g / dt^2| along random lines over M_g (the Taylor bound's curvature bound), one ratio per box.

    A random design (UAVs at 100 m, uniform phases) of n_slots slots; for each random box (the tests'
    :func:`tests.evaluation.certify.cases.random_box`) of a random slot with a finite M_g, n_lines random
    lines (a uniform point of the box, a uniform direction), each cut to its chord of the box, and g
    (irs_lib.model.gains.channel_gain, not the certify code) on a grid of n_grid points of the chord (the
    step at least FD_MIN_STEP_M; chords shorter than two steps are skipped); the second central
    difference's largest magnitude over the lines, divided by M_g. A ratio above 1 would break the bound.
    """
    region = JammerRegion.from_system(system)
    uav = np.column_stack([rng.uniform(0, 400, n_slots), rng.uniform(0, 200, n_slots), np.full(n_slots, 100.0)])
    theta = rng.uniform(0, 2 * np.pi, (n_slots, system.n_elements))
    model = FarFieldGain.from_design(system, uav, theta)
    ratios = []
    for _ in range(n_boxes):
        s = int(rng.integers(n_slots))
        lo, hi = random_box(region, rng, uav[s])
        m_g = model.box_bounds(np.array([s]), lo[None], hi[None]).hess_g[0]
        if not np.isfinite(m_g):
            continue
        x = rng.uniform(lo, hi, (n_lines, 3))
        v = rng.normal(size=(n_lines, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        with np.errstate(divide="ignore"):
            t1, t2 = (lo - x) / v, (hi - x) / v
        t_lo, t_hi = np.max(np.minimum(t1, t2), axis=1), np.min(np.maximum(t1, t2), axis=1)
        keep = t_hi - t_lo >= 2 * FD_MIN_STEP_M
        if not np.any(keep):
            continue
        x, v, t_lo, t_hi = x[keep], v[keep], t_lo[keep], t_hi[keep]
        step = np.maximum((t_hi - t_lo) / (n_grid - 1), FD_MIN_STEP_M)
        t = t_lo[:, None] + step[:, None] * np.arange(n_grid)[None]
        on_chord = t <= t_hi[:, None]
        pts = x[:, None, :] + np.minimum(t, t_hi[:, None])[..., None] * v[:, None, :]
        g = channel_gain(system, uav[s:s + 1], theta[s:s + 1], pts.reshape(-1, 3))[0].reshape(len(x), n_grid)
        d2 = np.abs(g[:, :-2] - 2.0 * g[:, 1:-1] + g[:, 2:]) / step[:, None] ** 2
        ratios.append(float(np.max(np.where(on_chord[:, 2:], d2, 0.0))) / m_g)
    return np.array(ratios)


def bench_curvature(n_boxes: int = 200, seed: int = 2) -> pd.DataFrame:
    """:func:`curvature_ratios` on both deployments (smoke profile, D_m = 20 m) with L = 10 x 10 and 2 x 2."""
    rows = []
    for label, irs in DEPLOYMENTS.items():
        for lx in (10, 2):
            system = resolve(load_params(ROOT / "params" / "smoke.yaml", [
                f"scenario.irs.position_m={irs}", f"scenario.irs.lx={lx}", f"scenario.irs.lz={lx}",
                "scenario.jammer_radius_m=20"]))
            r = curvature_ratios(system, np.random.default_rng(seed), n_boxes)
            rows.append({"design": label, "L": lx * lx, "boxes": len(r), "max": r.max(), "q99": np.quantile(r, 0.99),
                         "q90": np.quantile(r, 0.9), "median": np.median(r)})
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--irsg")
    ap.add_argument("--irsm")
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--curvature", action="store_true", help="measure sup|g''| / M_g instead (no designs needed)")
    ap.add_argument("--boxes", type=int, default=200, help="random boxes per configuration of --curvature")
    ap.add_argument("--models", nargs="+", metavar="DIR", help="saved designs to certify under both channel models")
    args = ap.parse_args()
    if args.curvature:
        print(bench_curvature(args.boxes).to_string(index=False))
        return
    if args.models:
        rows = [model_timing(folder, *load_solution(folder)[::2], args.tol) for folder in args.models]
        print(pd.DataFrame(rows).to_string(index=False))
        return
    if not (args.irsg and args.irsm):
        ap.error("--irsg and --irsm are required (or --curvature)")
    rows = []
    for (label, _), folder in zip(DEPLOYMENTS.items(), (args.irsg, args.irsm)):
        sol, _, system = load_solution(folder)
        rows.append(certify_timing(label, sol, system, args.tol, args.repeat))
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
