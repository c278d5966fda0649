"""``make bench``: the speed of every part, measured side by side in one run on the same instances.

Sections (each a table; ratios where a peer exists), also written to ``reports/benchmarks.md``:
1. P2 per slot at L = 16, 36, 64, 100: cvxpy+Clarabel (where it finishes), cvxpy+SCS, ``sdr_fast``
   (the structured interior point), ``bcd``; seconds per slot and gap to the SDR bound
   (:mod:`benchmarks.bench_p2`);
2. P2 batched at paper settings (N = 100 slots, L = 100, T = 10^3 samples): Algorithm 1 with ``bcd``;
3. P1: water-filling against cvxpy at N = 100 and 2000;
4. P3: one SCA step at N = 50, 100, 200, 1000 (first solve, including the build, and re-solves);
5. Algorithm 2 at paper settings (IRS-G, D_m = 20) with ``bcd`` and with ``sdr_fast``; the certified
   evaluation of its designs, and the same designs certified under the far-field and the exact channel
   side by side (``certify_models``, :func:`benchmarks.bench_certify.bench_channel_models`);
6. scaling of Algorithm 2 (``bcd``): time and peak memory of P1, P2, P3, the evaluation and the SDR
   check over N in {100, 200, 400, 1000} at L = 100 and L in {16, 100, 256, 1024} at N = 100, each
   size in a fresh process (:mod:`benchmarks.scaling`), with the log-log slope of every part;
   ``--quick`` leaves out N = 1000 and L = 1024;
7. ``dvc repro`` of the smoke profile in a copy of the repository, cold and warm.
The soak (``python -m benchmarks.soak``, :mod:`benchmarks.soak`) is not run here; its section of
``reports/benchmarks.md`` is kept when this rewrites the file.
Timings are wall-clock seconds on this machine, one BLAS thread. ``--only SECTION ...`` runs some
sections (e.g. ``python -m benchmarks.bench --only scaling --quick``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.bench_certify import bench_certified_evaluation, bench_channel_models
from benchmarks.bench_p2 import least_time
from benchmarks.soak import replace_section, soak_section
from irs_lib.model.rate import sinr_gap_db

ROOT = Path(__file__).resolve().parents[1]


def bench_p2_batched(n_slots=100, L_side=10, samples=1000) -> pd.DataFrame:
    """Algorithm 1 (bcd) on every slot of the initial trajectory at paper settings, and the SDR gap on 5 slots."""
    from irs_lib.config.loading import load_params
    from irs_lib.config.resolve import resolve
    from irs_lib.design.ao import Designer
    from irs_lib.design.initial_trajectory import initial_trajectory
    from irs_lib.solvers.phases.algorithm1 import design_phases, sdr_bounds_bps_hz
    from irs_lib.solvers.phases.settings import P2Settings

    rows = []
    for name, irs in (("IRS-G", "[201,100,5]"), ("IRS-M", "[251,50,5]")):
        p = load_params(ROOT / "params" / "paper.yaml",
                        [f"scenario.irs.position_m={irs}", f"scenario.irs.lx={L_side}",
                         f"scenario.irs.lz={L_side}", f"design.jammer_samples={samples}"])
        s = resolve(p)
        des = Designer(p, s)
        uav = initial_trajectory(s, "via_gn")[1:]
        a, b = des._p2_data(uav, np.full(s.n_slots, s.p_avg_w))
        noise = np.full(s.n_slots, s.noise_w)
        pd_, t = least_time(lambda: design_phases(a, b, noise, P2Settings(method="bcd", mu1=p.design.mu1)), 2)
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


def bench_p3(sizes=(50, 100, 200, 1000)) -> pd.DataFrame:
    from irs_lib.config.loading import load_params
    from irs_lib.config.resolve import resolve
    from irs_lib.design.ao import Designer
    from irs_lib.design.initial_trajectory import initial_trajectory
    from irs_lib.solvers.trajectory.frozen import frozen_coefficients
    from irs_lib.solvers.trajectory.sca import solve_p3

    rows = []
    for n in sizes:
        p = load_params(ROOT / "params" / "paper.yaml",
                        [f"mobility.flight_time_s={n * 0.5}", "design.jammer_samples=200"])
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
        rows.append({"N": n, "first solve incl. build (s)": first, "re-solve (s)": again,
                     "build and compile, first - re-solve (s)": first - again,
                     "re-solve per slot (ms)": 1e3 * again / n})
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
                     "P2 (s)": h["time_p2_s"].sum(), "P3 (s)": h["time_p3_s"].sum(),
                     "evaluation (s)": h["time_eval_s"].sum(),
                     "per-slot worst rate (bit/s/Hz)": m["rate_per_slot_worst_bps_hz"]})
    df = pd.DataFrame(rows)
    df["time / bcd"] = df["wall (s)"] / df["wall (s)"].iloc[0]
    return df


SCALING_N = (100, 200, 400, 1000)          # slots at L = 100
SCALING_L = (16, 100, 256, 1024)           # elements at N = 100 (square arrays)
SCALING_PARTS = ("P1", "P2", "P3", "evaluation", "SDR check")


def _scaling_point(n_slots: int, side: int, timeout_s: float = 1800.0) -> dict:
    """benchmarks.scaling in a fresh process for N slots (dt = 0.5 s) and a side x side IRS."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "benchmarks.scaling", f"mobility.flight_time_s={0.5 * n_slots}",
           f"scenario.irs.lx={side}", f"scenario.irs.lz={side}"]
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout_s, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _slopes(x, rows: list[dict], key) -> dict:
    """Log-log slope of key(row) against x over the rows (NaN with fewer than two positive values)."""
    out = {}
    for part in SCALING_PARTS + ("total",):
        y = np.array([key(r, part) for r in rows], dtype=float)
        ok = y > 0
        out[part] = float(np.polyfit(np.log(np.asarray(x)[ok]), np.log(y[ok]), 1)[0]) if ok.sum() >= 2 else float("nan")
    return out


def bench_scaling(quick: bool = False) -> str:
    """Algorithm 2's time and memory by part over N and over L (module docstring, section 6)."""
    sizes_n = SCALING_N[:-1] if quick else SCALING_N
    sizes_l = SCALING_L[:-1] if quick else SCALING_L
    points = {}
    for n, side in [(n, 10) for n in sizes_n] + [(100, int(round(np.sqrt(L)))) for L in sizes_l]:
        if (n, side) not in points:
            points[(n, side)] = _scaling_point(n, side)
            print(f"  scaling: N = {n}, L = {side * side}: {points[(n, side)]['wall_s']:.1f} s", flush=True)
    rows = []
    for r in points.values():
        row = {"N": r["N"], "L": r["L"], "iterations": r["iterations"], "wall (s)": r["wall_s"]}
        row.update({f"{part} (s)": r["time_s"][part] for part in SCALING_PARTS})
        row["peak RSS (GB)"] = r["run_peak_rss_gb"]
        row.update({f"{part} peak (GB)": r["peak_rss_gb"][part] for part in SCALING_PARTS})
        row["before the run (GB)"] = r["baseline_rss_gb"]
        rows.append(row)
    table = pd.DataFrame(rows)                                # the N sweep, then the L sweep

    def time_of(r, part):
        return r["wall_s"] if part == "total" else r["time_s"][part]

    def per_call(r, part):
        return (r["wall_s"] / max(r["iterations"], 1) if part == "total"
                else r["time_s"][part] / max(r["calls"][part], 1))

    def memory_of(r, part):                  # above the resident memory before the run
        peak = r["run_peak_rss_gb"] if part == "total" else r["peak_rss_gb"][part]
        return peak - r["baseline_rss_gb"]

    by_n = [points[(n, 10)] for n in sizes_n]
    by_l = [points[(100, int(round(np.sqrt(L))))] for L in sizes_l]
    slopes = []
    for label, x, pts in (("N (L = 100)", [r["N"] for r in by_n], by_n), ("L (N = 100)", [r["L"] for r in by_l], by_l)):
        for what, key in (("time", time_of), ("time per call", per_call), ("memory above start", memory_of)):
            slopes.append({"growth in": label, "of": what, **_slopes(x, pts, key)})
    return (f"{_table(table, '.3g')}\n\nFitted exponents (log-log slope; 'total' is the wall time, per AO "
            f"iteration for 'time per call', and the run's peak; memory above the resident size before the run):\n\n"
            f"{_table(pd.DataFrame(slopes), '.3g')}")


def bench_dvc_smoke() -> pd.DataFrame:
    """Cold and warm ``dvc repro`` of the smoke profile in a fresh copy of the tracked files."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}", "DVC_NO_ANALYTICS": "1",
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split("\0")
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
    "certify_models": ("Certification under the far-field and the exact channel, the same designs side by side "
                       "(paper settings, each model on its own region, tolerance 1e-3, one core)",
                       bench_channel_models),
    "scaling": ("Scaling of Algorithm 2 in N and L: time and peak memory by part (fresh process per size)",
                bench_scaling),
    "dvc": ("dvc repro of the smoke profile", bench_dvc_smoke),
}


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    from benchmarks.bench_p2 import run as run_p2
    from irs_lib.io import atomic

    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench", description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="*", choices=list(SECTIONS), help="run only these sections")
    parser.add_argument("--quick", action="store_true", help="scaling section without N = 1000 and L = 1024")
    parser.add_argument("--out", default=str(ROOT / "reports" / "benchmarks.md"))
    args = parser.parse_args(argv)
    threadpool_limits(1)
    parts = ["# Benchmarks", "", f"Machine: {os.cpu_count()} cores; one BLAS thread; wall-clock seconds.", ""]
    for key, (title, fn) in SECTIONS.items():
        if args.only and key not in args.only:
            continue
        t0 = time.perf_counter()
        df = run_p2() if key == "p2" else bench_scaling(args.quick) if key == "scaling" else fn()
        table = df if isinstance(df, str) else _table(df)
        block = f"## {title}\n\n{table}\n\n(section took {time.perf_counter() - t0:.0f} s)\n"
        print(block, flush=True)
        parts.append(block)
    text = "\n".join(parts)
    previous = Path(args.out).read_text() if Path(args.out).is_file() else ""
    if soak_section(previous):      # the soak is not run here (python -m benchmarks.soak): its section is kept
        text = replace_section(text, soak_section(previous))
    atomic.write_text(args.out, text)
    print(f"-> {args.out}")
    return 0


def _table(df: pd.DataFrame, floatfmt: str = ".4g") -> str:
    return df.to_markdown(index=False, floatfmt=floatfmt) if _has_tabulate() else df.to_string(index=False)


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


if __name__ == "__main__":
    raise SystemExit(main())
