"""Time the certified worst case (irs_lib.evaluation.certify) on real designs of both deployments.

``make bench`` runs :func:`bench_certified_evaluation` (section ``certify``): it designs IRS-G and IRS-M
at the paper's settings (N = 100, L = 100, D_m = 20 m) and times the reported evaluation, whose worst
cases are certified to 1e-3 bit/s/Hz, on one core. Standalone, on saved designs:
``python -m benchmarks.bench_certify --irsg DIR --irsm DIR [--tol 1e-3] [--repeat 1]`` (DIR from
``python -m irs_lib solve params/paper.yaml --out DIR --no-rrd``, with
``--set "scenario.irs.position_m=[251,50,5]"`` for IRS-M).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.certify import CertifySettings, certify_worst_case
from irs_lib.io.solution import load_solution
from irs_lib.model.gains import signal_gain

ROOT = Path(__file__).resolve().parents[1]
DEPLOYMENTS = {"IRS-G (201,100,5)": [201.0, 100.0, 5.0], "IRS-M (251,50,5)": [251.0, 50.0, 5.0]}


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--irsg", required=True)
    ap.add_argument("--irsm", required=True)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    rows = []
    for (label, _), folder in zip(DEPLOYMENTS.items(), (args.irsg, args.irsm)):
        sol, _, system = load_solution(folder)
        rows.append(certify_timing(label, sol, system, args.tol, args.repeat))
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
