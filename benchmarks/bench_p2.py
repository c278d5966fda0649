"""Benchmark of the P2.5 solvers (SDR of the per-slot phase problem P2.3), and its test instances.

Run as ``python -m benchmarks.bench_p2``. For each L it builds the SAME random instances for every
solver and prints seconds per slot for cvxpy+Clarabel, cvxpy+SCS and the structured interior-point
method of :mod:`irs_lib.solvers.phases.ipm`, the relative value difference of each to the best reference, and
the speed-up of the IPM over the fastest general solver, and the batched coordinate ascent of
:mod:`irs_lib.solvers.phases.bcd` with its time per slot and its SINR gap in dB to the SDR bound.
All timings run on one BLAS thread (and one Clarabel thread), which is also what these small
dense kernels run fastest on when the machine is shared; main() prints the time of one
101 x 101 complex matrix product before and after as a yardstick of the machine's state.

Instances (:mod:`tests.helpers.instances`, the project's own channel model):

* line of sight (``los_instance``): the paper's IRS-G geometry with Lx = Lz = sqrt(L) elements, the
  UAV at a random point of the straight path q0 -> qN, T = 20 jammer positions uniform in the 20 m
  ball around the nominal centre, signal and jammer power 1 W, the paper's noise power; B with random
  weights alpha (sum 1): rank-one dominated.
* i.i.d. Rayleigh (``rayleigh_instance``): a, b_t ~ CN(0, I), T = 20..50 samples with random
  weights; with T < n the jammer can be nulled by a high-rank V and the relaxation is not tight.
"""

from __future__ import annotations

import time

import cvxpy as cp
import numpy as np
import pandas as pd

from irs_lib.core.units import linear_to_db
from irs_lib.solvers.phases.bcd import solve_p23_bcd
from irs_lib.solvers.phases.ipm import solve_p25_ipm, solve_p25_ipm_batch
from irs_lib.solvers.phases.sdr import CLARABEL_OPTIONS, solve_p25_cvxpy_any_status
from tests.helpers.instances import (
    blas_threads,
    los_instance,
    rayleigh_instance,
    signal_vector,
)


def cvxpy_p25(solver: str, **options):
    """solve(A, B, noise) -> (value, status, seconds) through the library's one cvxpy formulation of
    P2.5 (:func:`irs_lib.solvers.phases.sdr.solve_p25_cvxpy_any_status`), with the given solver options."""
    def solve(A, B, noise):
        result, status = solve_p25_cvxpy_any_status(A, B, noise, solver=solver, solver_options=options)
        ok = result is not None and status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
        seconds = result.solve_time_s if result is not None else float("nan")
        return (result.value if ok else float("nan")), status, seconds

    return solve


FAMILIES = {"los": los_instance, "rayleigh": rayleigh_instance}


def least_time(fn, repeats=3):
    """(result of the last call, least wall time of `repeats` calls, seconds)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return out, best


def run(
    Ls=(16, 36, 64, 100),
    n_slots: int = 2,
    seed: int = 0,
    clarabel_max_L: int = 36,
    scs_max_L: int = 64,
    scs_eps: float = 1e-7,
    repeats: int = 3,
    threads: int = 1,
):
    """Time the P2.5 solvers on the same instances: n_slots line-of-sight and n_slots Rayleigh
    slots per L (generator seeded once per L from `seed`).

    Solvers: cvxpy+Clarabel (L <= clarabel_max_L; it grows like n^5-n^6), cvxpy+SCS
    (eps = scs_eps, L <= scs_max_L), the IPM one slot at a time ("ipm") and all slots of a family
    in one call ("ipm_batch"), and the coordinate ascent of irs_lib.solvers.phases.bcd
    ("bcd", a feasible unit-modulus point: its gap to the SDR bound is reported in dB).
    The cvxpy problems are compiled once per L (Parameters) before timing; the fast solvers take
    the least of `repeats` runs. BLAS and Clarabel run on `threads` threads.

    Returns a pandas.DataFrame, one row per (L, family, solver): seconds_per_slot, max_rel_diff
    (largest |value - reference| / reference over the slots; reference = Clarabel when optimal,
    else SCS when optimal), max_rel_diff_vs_ipm (the same against the IPM's certified value),
    max_ipm_gap (the IPM's certified relative gap), bcd_gap_db_mean/max, statuses.
    """
    rows = []
    with blas_threads(threads):
        for L in Ls:
            rng = np.random.default_rng([seed, L])
            general = {}
            if L <= clarabel_max_L:
                general["clarabel"] = cvxpy_p25("CLARABEL", max_threads=threads, **CLARABEL_OPTIONS)
            if L <= scs_max_L:
                general["scs"] = cvxpy_p25("SCS", eps_abs=scs_eps, eps_rel=scs_eps, max_iters=200_000)
            for family, make in FAMILIES.items():
                cases = [make(L, rng) for _ in range(n_slots)]
                A = np.stack([c[0] for c in cases])
                B = np.stack([c[1] for c in cases])
                noise = np.array([c[2] for c in cases])
                values, seconds, statuses = {}, {}, {}
                ref = np.full(n_slots, np.nan)
                for name in ("scs", "clarabel"):  # reference: Clarabel where optimal, else SCS
                    if name not in general:
                        continue
                    general[name](*cases[0])       # compile the problem once, outside the timings
                    out = [general[name](*c) for c in cases]
                    values[name] = np.array([o[0] for o in out])
                    seconds[name] = sum(o[2] for o in out) / n_slots
                    statuses[name] = sorted({o[1] for o in out})
                    ref = np.where([o[1] == cp.OPTIMAL for o in out], values[name], ref)
                single, t_single = least_time(lambda: [solve_p25_ipm(*c) for c in cases], repeats)
                batch, t_batch = least_time(lambda: solve_p25_ipm_batch(A, B, noise), repeats)
                values["ipm"] = np.array([r.value for r in single])
                values["ipm_batch"] = np.array([r.value for r in batch])
                seconds["ipm"], seconds["ipm_batch"] = t_single / n_slots, t_batch / n_slots
                statuses["ipm"] = sorted({r.status for r in single})
                statuses["ipm_batch"] = sorted({r.status for r in batch})
                ipm_gap = max(r.duality_gap for r in single)
                # the batched coordinate ascent: a feasible point, its gap to the SDR bound in dB
                a = np.stack([signal_vector(Ai / ni) for Ai, ni in zip(A, noise)])
                res, t_bcd = least_time(lambda: solve_p23_bcd(a, B / noise[:, None, None], 1.0), repeats)
                values["bcd"] = np.asarray(res.value, dtype=float)
                seconds["bcd"] = t_bcd / n_slots
                statuses["bcd"] = sorted(
                    {"converged" if c else "not converged" for c in res.converged}
                )
                bcd_db = linear_to_db(values["ipm"] / values["bcd"])
                for name in values:
                    rows.append(
                        dict(
                            L=L,
                            family=family,
                            solver=name,
                            slots=n_slots,
                            seconds_per_slot=seconds[name],
                            max_rel_diff=float(np.nanmax(np.abs(values[name] - ref) / ref))
                            if np.any(np.isfinite(ref))
                            else float("nan"),
                            max_rel_diff_vs_ipm=float(
                                np.max(np.abs(values[name] - values["ipm"]) / values["ipm"])
                            ),
                            max_ipm_gap=ipm_gap if name.startswith("ipm") else float("nan"),
                            bcd_gap_db_mean=float(np.mean(bcd_db)) if name == "bcd" else np.nan,
                            bcd_gap_db_max=float(np.max(bcd_db)) if name == "bcd" else np.nan,
                            statuses=",".join(statuses[name]),
                        )
                    )
    return pd.DataFrame(rows)


def summary_table(df):
    """One row per L and family: seconds per slot of each solver side by side, the IPM's speed-up
    over the fastest general solver (single-slot and batched), agreement and the BCD gap."""
    wide = df.pivot_table(index=["L", "family"], columns="solver", values="seconds_per_slot")
    general = [c for c in ("clarabel", "scs") if c in wide.columns]
    out = pd.DataFrame(index=wide.index)
    for col in ("clarabel", "scs", "ipm", "ipm_batch", "bcd"):
        if col in wide.columns:
            out[f"{col}_s"] = wide[col]
    if general:
        fastest = wide[general].min(axis=1)
        out["speedup_ipm"] = fastest / wide["ipm"]
        out["speedup_ipm_batch"] = fastest / wide["ipm_batch"]
    diffs = df.pivot_table(index=["L", "family"], columns="solver", values="max_rel_diff")
    for col in ("scs", "ipm"):
        if col in diffs.columns:
            out[f"rel_diff_{col}"] = diffs[col]
    vs_ipm = df.pivot_table(index=["L", "family"], columns="solver", values="max_rel_diff_vs_ipm")
    for col in ("clarabel", "scs"):
        if col in vs_ipm.columns:
            out[f"{col}_vs_ipm"] = vs_ipm[col]
    gaps = df[df.solver == "ipm"].set_index(["L", "family"])["max_ipm_gap"]
    out["ipm_certified_gap"] = gaps
    if "bcd" in set(df.solver):
        bcd = df[df.solver == "bcd"].set_index(["L", "family"])
        out["bcd_gap_db_max"] = bcd["bcd_gap_db_max"]
    return out


def matmul_probe_us(n: int = 101, threads: int = 1, repeats: int = 50) -> float:
    """Least time (microseconds) of one n x n complex matrix product on `threads` BLAS threads: a
    yardstick printed next to the timings, which vary with the load of a shared machine."""
    rng = np.random.default_rng(0)
    M = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    with blas_threads(threads):
        _, best = least_time(lambda: M @ M, repeats)
    return best * 1e6


def main():
    """Run the benchmark with its defaults and print the summary table (a few minutes)."""
    start = time.perf_counter()
    probe_before = matmul_probe_us()
    df = run()
    probe_after = matmul_probe_us()
    fmt = "{:.3g}".format
    with pd.option_context("display.width", 200, "display.max_columns", 30,
                           "display.float_format", fmt):
        print(df.to_string(index=False))
        print()
        print(summary_table(df).to_string())
    print(f"\nSingle BLAS thread; a 101 x 101 complex product took "
          f"{probe_before:.0f} us before and {probe_after:.0f} us after the run. "
          f"Total {time.perf_counter() - start:.0f} s.")


if __name__ == "__main__":
    main()
