"""``make bench``: the speed of every part, measured side by side in one run on the same instances.

Sections (each a table; ratios where a peer exists), also written to ``reports/benchmarks.md``:
1. P2 per slot at L = 16, 36, 64, 100: cvxpy+Clarabel (where it finishes), cvxpy+SCS, ``sdr_fast``
   (the structured interior point), ``bcd``; seconds per slot and gap to the SDR bound
   (:mod:`benchmarks.bench_p2`);
2. P2 batched at paper settings (N = 100 slots, L = 100, T = 10^3 samples): Algorithm 1 with ``bcd``;
3. P1: water-filling against cvxpy at N = 100 and 2000;
4. P3: one SCA step at N = 50, 100, 200 (first solve, including the build, and re-solves);
5. Algorithm 2 at paper settings (IRS-G, D_m = 20) with ``bcd`` and with ``sdr_fast``;
6. ``dvc repro`` of the smoke profile in a copy of the repository, cold and warm.
Timings are wall-clock seconds on this machine, one BLAS thread.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.bench_certify import bench_certified_evaluation
from benchmarks.bench_p2 import least_time
from irs_lib.model.rate import sinr_gap_db

ROOT = Path(__file__).resolve().parents[1]


def bench_p2_batched(n_slots=100, L_side=10, samples=1000) -> pd.DataFrame:
    """Algorithm 1 (bcd) on every slot of the initial trajectory at paper settings, and the SDR gap on 5 slots."""
    from irs_lib.config.loading import load_params
    from irs_lib.config.resolve import resolve
    from irs_lib.design.ao import Designer
    from irs_lib.design.initial_trajectory import initial_trajectory
    from irs_lib.solvers.phases.algorithm1 import design_phases, sdr_bounds_bps_hz

    rows = []
    for name, irs in (("IRS-G", "[201,100,5]"), ("IRS-M", "[251,50,5]")):
        p = load_params(ROOT / "params" / "paper.yaml", [f"scenario.irs.position_m={irs}", f"scenario.irs.lx={L_side}",
                                                        f"scenario.irs.lz={L_side}", f"design.jammer_samples={samples}"])
        s = resolve(p)
        des = Designer(p, s)
        uav = initial_trajectory(s, "via_gn")[1:]
        a, b = des._p2_data(uav, np.full(s.n_slots, s.p_avg_w))
        noise = np.full(s.n_slots, s.noise_w)
        pd_, t = least_time(lambda: design_phases(a, b, noise, method="bcd", mu1=p.design.mu1), 2)
        slots = np.linspace(0, s.n_slots - 1, 5).round().astype(int)
        t0 = time.perf_counter()
        bound = sdr_bounds_bps_hz(a, b, noise, pd_.alpha, slots)
        t_sdr = (time.perf_counter() - t0) / len(slots)
        got = pd_.objective_bps_hz[slots]
        gap_db = sinr_gap_db(bound, got)
        rows.append({"geometry": name, "slots": s.n_slots, "L": s.n_elements, "T": len(des.samples_m),
                     "bcd ms/slot (Algorithm 1, all alpha iterations)": 1e3 * t / s.n_slots,
                     "max alpha iterations": int(pd_.alpha_iterations.max()),
                     "sdr_fast ms/slot (bound)": 1e3 * t_sdr, "max gap to SDR bound (dB)": float(gap_db.max())})
    return pd.DataFrame(rows)


def bench_p1(sizes=(100, 2000), seed=0) -> pd.DataFrame:
    from irs_lib.solvers.power import p1_objective_bps_hz, power_cvxpy, water_filling

    rows = []
    for n in sizes:
        rng = np.random.default_rng([seed, n])
        gain = 10 ** rng.uniform(6, 9, n)                 # SINR per watt, 60-90 dB
        pw, t_wf = least_time(lambda: water_filling(gain, 1.0, 1.5))
        pc, t_cv = least_time(lambda: power_cvxpy(gain, 1.0, 1.5), 2)
        rows.append({"N": n, "water-filling ms": 1e3 * t_wf, "cvxpy+Clarabel ms": 1e3 * t_cv, "speed-up": t_cv / t_wf,
                     "rate difference (bit/s/Hz)": abs(p1_objective_bps_hz(pw, gain) - p1_objective_bps_hz(pc, gain))})
    return pd.DataFrame(rows)


def bench_p3(sizes=(50, 100, 200)) -> pd.DataFrame:
    from irs_lib.config.loading import load_params
    from irs_lib.config.resolve import resolve
    from irs_lib.design.ao import Designer
    from irs_lib.design.initial_trajectory import initial_trajectory
    from irs_lib.solvers.trajectory.frozen import frozen_coefficients
    from irs_lib.solvers.trajectory.sca import solve_p3

    rows = []
    for n in sizes:
        p = load_params(ROOT / "params" / "paper.yaml", [f"mobility.flight_time_s={n * 0.5}", "design.jammer_samples=200"])
        s = resolve(p)
        des = Designer(p, s)
        q = initial_trajectory(s, "via_gn")
        theta, _ = des.phases(q[1:], np.full(n, s.p_avg_w))
        pw = np.full(n, s.p_avg_w)
        model = frozen_coefficients(s, q, theta, des.samples_m)
        t0 = time.perf_counter()
        solve_p3(s, q, pw, model, trust_region_m=20.0, max_sca_iterations=1)
        first = time.perf_counter() - t0
        _, again = least_time(lambda: solve_p3(s, q, pw, model, trust_region_m=20.0, max_sca_iterations=1), 3)
        rows.append({"N": n, "first solve incl. build (s)": first, "re-solve (s)": again, "re-solve per slot (ms)": 1e3 * again / n})
    return pd.DataFrame(rows)


def bench_ao() -> pd.DataFrame:
    from irs_lib.config.loading import load_params
    from irs_lib.design.schemes import run_scheme

    rows = []
    for method in ("bcd", "sdr_fast"):
        p = load_params(ROOT / "params" / "paper.yaml", [f"design.p2_method={method}"])
        t0 = time.perf_counter()
        run = run_scheme(p)
        wall = time.perf_counter() - t0
        h = pd.DataFrame(run.result.history)
        m = run.metrics()
        rows.append({"P2 method": method, "iterations": m["ao_iterations"], "wall (s)": wall,
                     "P2 (s)": h["time_p2_s"].sum(), "P3 (s)": h["time_p3_s"].sum(), "evaluation (s)": h["time_eval_s"].sum(),
                     "per-slot worst rate (bit/s/Hz)": m["rate_per_slot_worst_bps_hz"]})
    df = pd.DataFrame(rows)
    df["time / bcd"] = df["wall (s)"] / df["wall (s)"].iloc[0]
    return df


def bench_dvc_smoke() -> pd.DataFrame:
    """Cold and warm ``dvc repro`` of the smoke profile in a fresh copy of the tracked files."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}", "DVC_NO_ANALYTICS": "1",
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split("\0")
    with tempfile.TemporaryDirectory() as tmp:
        repo = Path(tmp) / "repo"
        for f in filter(None, files):
            if (ROOT / f).is_file():
                (repo / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / f, repo / f)
        (repo / "params" / "pipeline.yaml").write_text("profile: smoke\n")
        env["PYTHONPATH"] = str(repo)
        subprocess.run("git init -q && git add -A && git -c user.name=b -c user.email=b@localhost commit -qm bench",
                       shell=True, cwd=repo, check=True, env=env)
        out = []
        for kind in ("cold", "warm"):
            t0 = time.perf_counter()
            subprocess.run(["dvc", "repro"], cwd=repo, check=True, env=env, capture_output=True)
            out.append({"dvc repro (smoke profile)": kind, "wall (s)": time.perf_counter() - t0})
    return pd.DataFrame(out)


SECTIONS = {
    "p2": ("P2 per slot: SDR solvers and coordinate ascent on the same instances", None),
    "p2batch": ("P2 batched at paper settings (Algorithm 1, N = 100, L = 100, T = 10^3)", bench_p2_batched),
    "p1": ("P1: water-filling against cvxpy", bench_p1),
    "p3": ("P3: one SCA step with the S-procedure LMIs", bench_p3),
    "ao": ("Algorithm 2 at paper settings (IRS-G, D_m = 20 m)", bench_ao),
    "certify": ("Certified evaluation at paper settings (N = 100, L = 100, D_m = 20 m, tolerance 1e-3, one core)",
                bench_certified_evaluation),
    "dvc": ("dvc repro of the smoke profile", bench_dvc_smoke),
}


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    from benchmarks.bench_p2 import run as run_p2
    from irs_lib.io import atomic

    parser = argparse.ArgumentParser(prog="python -m irs_lib.bench", description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="*", choices=list(SECTIONS), help="run only these sections")
    parser.add_argument("--out", default=str(ROOT / "reports" / "benchmarks.md"))
    args = parser.parse_args(argv)
    threadpool_limits(1)
    parts = ["# Benchmarks", "", f"Machine: {os.cpu_count()} cores; one BLAS thread; wall-clock seconds.", ""]
    for key, (title, fn) in SECTIONS.items():
        if args.only and key not in args.only:
            continue
        t0 = time.perf_counter()
        df = run_p2() if key == "p2" else fn()
        table = df.to_markdown(index=False, floatfmt=".4g") if _has_tabulate() else df.to_string(index=False)
        block = f"## {title}\n\n{table}\n\n(section took {time.perf_counter() - t0:.0f} s)\n"
        print(block, flush=True)
        parts.append(block)
    atomic.write_text(args.out, "\n".join(parts))
    print(f"-> {args.out}")
    return 0


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


if __name__ == "__main__":
    raise SystemExit(main())
