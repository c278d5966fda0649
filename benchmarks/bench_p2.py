"""Benchmark of the P2.5 solvers (SDR of the per-slot phase problem P2.3), and its test instances.

Run as ``python -m irs_lib.bench_p2``. For each L it builds the SAME random instances for every
solver and prints seconds per slot for cvxpy+Clarabel, cvxpy+SCS and the structured interior-point
method of :mod:`irs_lib.solvers.phases.ipm`, the relative value difference of each to the best reference, and
the speed-up of the IPM over the fastest general solver. When :mod:`irs_lib.solvers.phases.bcd` provides a
batched coordinate ascent, its time per slot and its SINR gap in dB to the SDR bound are added.
All timings run on one BLAS thread (and one Clarabel thread), which is also what these small
dense kernels run fastest on when the machine is shared; main() prints the time of one
101 x 101 complex matrix product before and after as a yardstick of the machine's state.

Instances (:mod:`irs_lib.instances`, the project's own channel model):

* line of sight (``los_instance``): the paper's IRS-G geometry with Lx = Lz = sqrt(L) elements, the
  UAV at a random point of the straight path q0 -> qN, T = 20 jammer positions uniform in the 20 m
  ball around the nominal centre, signal and jammer power 1 W, the paper's noise power; B with random
  weights alpha (sum 1): rank-one dominated.
* i.i.d. Rayleigh (``rayleigh_instance``): a, b_t ~ CN(0, I), T = 20..50 samples with random
  weights; with T < n the jammer can be nulled by a high-rank V and the relaxation is not tight.
"""

from __future__ import annotations

import ctypes
import glob
import importlib
import os
import time
import warnings
from contextlib import contextmanager

import cvxpy as cp
import numpy as np

from tests.helpers.instances import (
    jammer_ball_samples,
    los_p2_instance,
    paper_system,
    rayleigh_p2_instance,
)

SIGNAL_POWER_W = 1.0
JAMMER_POWER_W = 1.0


def _weighted_gram(b: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """sum_t w_t conj(b_t) b_t^T for b (T, n), w (T,) -> (n, n) Hermitian PSD."""
    return np.einsum("t,ti,tj->ij", weights, np.conj(b), b)


def los_instance(L: int, rng: np.random.Generator, T: int = 20):
    """Line-of-sight P2.5 data of one slot: the paper's IRS-G geometry (irs_lib.instances), the UAV at a
    random point of the straight path q0 -> qN, T jammer positions uniform in the 20 m ball.

    L must be a perfect square (Lx = Lz = sqrt(L)). Returns (A, B, noise): A = p conj(a) a^T and
    B (n, n) complex in W, n = L + 1, noise in W.
    """
    side = int(round(np.sqrt(L)))
    if side * side != L:
        raise ValueError(f"L = {L} is not a perfect square")
    system = paper_system(side, side)
    uav = system.q_start_m + rng.random() * (system.q_end_m - system.q_start_m)
    a, b, noise = los_p2_instance(system, uav[None, :], jammer_ball_samples(system, (1, T), rng), SIGNAL_POWER_W, JAMMER_POWER_W)
    weights = rng.random(T)
    weights /= weights.sum()
    return np.outer(np.conj(a[0]), a[0]), _weighted_gram(b[0], weights), float(noise[0])


def rayleigh_instance(L: int, rng: np.random.Generator, T: int | None = None, noise: float = 0.1):
    """i.i.d. Rayleigh P2.5 data: a, b_t ~ CN(0, I_n), T samples (default 20..50) with random
    weights summing to 1; B = sum_t alpha_t conj(b_t) b_t^T (jamming power comparable to the
    signal's, tr B ~ tr A ~ n); noise as given.

    Returns (A, B, noise) with A, B (n, n) complex, n = L + 1.
    """
    if T is None:
        T = int(rng.integers(20, 51))
    a, b, _ = rayleigh_p2_instance(rng, 1, L, T)
    weights = rng.random(T)
    weights /= weights.sum()
    return np.outer(np.conj(a[0]), a[0]), _weighted_gram(b[0], weights), noise


def signal_vector(A: np.ndarray) -> np.ndarray:
    """a (n,) with A = conj(a) a^T, up to a common phase (which |a @ s|^2 ignores): A (n, n)."""
    j = int(np.argmax(np.real(np.diag(A))))
    return A[j, :] / np.sqrt(np.real(A[j, j]))


@contextmanager
def blas_threads(n_threads: int):
    """Set the thread count of numpy's and scipy's bundled OpenBLAS for a block (no-op where the
    libraries do not expose it); restores the previous counts. Used for single-core timings."""
    libs = []
    for pkg in ("numpy", "scipy"):
        root = os.path.dirname(importlib.import_module(pkg).__file__)
        folder = os.path.join(root, "..", pkg + ".libs")
        for path in glob.glob(os.path.join(folder, "libscipy_openblas*.so*")):
            lib = ctypes.CDLL(path)
            for suffix in ("64_", ""):
                get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    libs.append((get, put, get()))
                    put(n_threads)
                    break
    try:
        yield
    finally:
        for _, put, previous in libs:
            put(previous)


class CvxpyP25:
    """P2.5 in cvxpy for one n, built once with Parameters (DPP) and re-solved per slot.

    Data are scaled as in irs_lib.solvers.phases.ipm: divided by d = tr(B) + noise, so that the parameters
    A/d, B/d are of size one and sigma/d <= 1. solve(A, B, noise) returns (value, status, seconds)
    with value the P2.5 value (linear SINR).
    """

    def __init__(self, n: int, solver: str, **options):
        self.solver, self.options = solver, options
        self.A = cp.Parameter((n, n), hermitian=True)
        self.B = cp.Parameter((n, n), hermitian=True)
        self.sigma = cp.Parameter(nonneg=True)
        X = cp.Variable((n, n), hermitian=True)
        k = cp.Variable(nonneg=True)
        cons = [
            cp.real(cp.diag(X)) == k,
            cp.real(cp.trace(self.B @ X)) + self.sigma * k == 1,
            X >> 0,
        ]
        self.problem = cp.Problem(cp.Maximize(cp.real(cp.trace(self.A @ X))), cons)
        assert self.problem.is_dpp()
        self.problem.get_problem_data(solver)  # compile once, outside the timings

    def solve(self, A, B, noise):
        d = float(np.real(np.trace(B))) + noise
        self.A.value, self.B.value, self.sigma.value = A / d, B / d, noise / d
        start = time.perf_counter()
        try:
            with warnings.catch_warnings():  # "may be inaccurate": the status is reported
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=self.solver, **self.options)
            status = self.problem.status
        except cp.SolverError as err:
            status = f"error: {err}"
        seconds = time.perf_counter() - start
        ok = status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
        return (float(self.problem.value) if ok else float("nan")), status, seconds


def bcd_hook():
    """The batched coordinate ascent of irs_lib.solvers.phases.bcd, or None when that module (or its
    solve_p23_bcd(a (N, M), B (N, M, M), noise (N,)) -> result with .value (N,)) is missing."""
    try:
        module = importlib.import_module("irs_lib.solvers.phases.bcd")
    except ImportError:
        return None
    return getattr(module, "solve_p23_bcd", None)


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
    in one call ("ipm_batch"), and the coordinate ascent of irs_lib.solvers.phases.bcd when present
    ("bcd", a feasible unit-modulus point: its gap to the SDR bound is reported in dB).
    The cvxpy problems are compiled once per L (Parameters) before timing; the fast solvers take
    the least of `repeats` runs. BLAS and Clarabel run on `threads` threads.

    Returns a pandas.DataFrame, one row per (L, family, solver): seconds_per_slot, max_rel_diff
    (largest |value - reference| / reference over the slots; reference = Clarabel when optimal,
    else SCS when optimal), max_rel_diff_vs_ipm (the same against the IPM's certified value),
    max_ipm_gap (the IPM's certified relative gap), bcd_gap_db_mean/max, statuses.
    """
    import pandas as pd

    from irs_lib.solvers.phases.ipm import solve_p25_ipm, solve_p25_ipm_batch

    bcd = bcd_hook()
    rows = []
    with blas_threads(threads):
        for L in Ls:
            rng = np.random.default_rng([seed, L])
            n = L + 1
            general = {}
            if L <= clarabel_max_L:
                general["clarabel"] = CvxpyP25(n, "CLARABEL", max_threads=threads)
            if L <= scs_max_L:
                general["scs"] = CvxpyP25(n, "SCS", eps=scs_eps, max_iters=200_000)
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
                    out = [general[name].solve(*c) for c in cases]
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
                bcd_db = None
                if bcd is not None:
                    a = np.stack([signal_vector(Ai / ni) for Ai, ni in zip(A, noise)])
                    res, t_bcd = least_time(lambda: bcd(a, B / noise[:, None, None], 1.0), repeats)
                    values["bcd"] = np.asarray(res.value, dtype=float)
                    seconds["bcd"] = t_bcd / n_slots
                    statuses["bcd"] = sorted(
                        {"converged" if c else "not converged" for c in res.converged}
                    )
                    bcd_db = 10 * np.log10(values["ipm"] / values["bcd"])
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
    import pandas as pd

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
    """Run the benchmark with its defaults and print the summary table (about 2-4 minutes)."""
    import pandas as pd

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
    hook = "irs_lib.solvers.phases.bcd.solve_p23_bcd" if bcd_hook() is not None else "missing (bcd_hook)"
    print(f"\nBCD: {hook}. Single BLAS thread; a 101 x 101 complex product took "
          f"{probe_before:.0f} us before and {probe_after:.0f} us after the run. "
          f"Total {time.perf_counter() - start:.0f} s.")


if __name__ == "__main__":
    main()
