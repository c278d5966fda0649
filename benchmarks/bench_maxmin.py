"""Benchmark of the max-min phase design (P2 against the worst of the T jammer samples).

Run from the repository root:

    OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_maxmin [--ao] [--large-slots 4]

P2 instances at the paper's settings (params/paper.yaml: N = 100 slots, L = 10 x 10, T = 1000
jammer samples, D_m = 20 m): the initial trajectory Q^(0), p = p_avg, for IRS-G (201, 100, 5)
and IRS-M (251, 50, 5). For each deployment it prints, side by side, the wall time and the worst-
sample SINR (mean over slots, dB, and the mean worst-sample rate in bit/s/Hz) of

* bcd: the paper's Algorithm 1 (eq. 12 weights, P2.3 by coordinate ascent), design_phases "bcd";
* maxmin (batched): design_phases "maxmin" (Algorithm 1, then irs_lib.solvers.phases.maxmin from its
  phases), and the refinement alone (design_maxmin_batched);
* maxmin (per-slot reference): the independent scipy refinement of
  tests/solvers/phases/reference_maxmin.py, from the same Algorithm-1 phases, on --reference-slots
  slots;

and the max-min SDR gap (bound - achieved, dB) on --gap-slots slots (dual bound by the structured
IPM of irs_lib.solvers.phases.ipm, 32 samples). --ao also runs Algorithm 2
(irs_lib.design.schemes.run_scheme) with p2_method bcd and maxmin and prints the wall times.
Both P2 designs use the settings Algorithm 2 uses (irs_lib.design.settings.p2_settings).
--large-slots n times one max-min refinement at L = 32 x 32 = 1024 on n slots, from the aligned
phases (Algorithm 1 is not run at that size: its factored weighted matrix caches T L^2 outer
products, 16 GiB at T = 1000, L = 1024). --kernels times, at IRS-M, one evaluation of the smoothed
min for all N slots (amplitudes and gradient, :mod:`irs_lib.solvers.phases.maxmin`) and the
outer-product table of B that P2 computes once per run and B of all slots from it
(:class:`irs_lib.model.jamming_samples.FactoredJamming`).
Timings are wall times on one BLAS thread (the least of --repeats runs where cheap); the load
average is printed because other processes share the machine.
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.design.schemes import run_scheme
from irs_lib.design.settings import p2_settings
from irs_lib.model.gains import factored_link_vectors, link_vectors
from irs_lib.model.jammer import design_samples
from irs_lib.model.jamming_samples import FactoredJamming
from irs_lib.solvers.phases.algorithm1 import design_phases
from irs_lib.solvers.phases.maxmin import (
    MaxminBoundOptions,
    _Jammer,
    _smoothed,
    design_maxmin_batched,
    maxmin_sdr_bound,
)
from irs_lib.solvers.phases.unit_modulus import aligned_unit_modulus, phases_of
from tests.solvers.phases.reference_maxmin import reference_maxmin

ROOT = Path(__file__).resolve().parents[1]
DEPLOYMENTS = {"IRS-G": (201.0, 100.0, 5.0), "IRS-M": (251.0, 50.0, 5.0)}


def p2_instance(irs_m, lx: int = 10, lz: int = 10, n_slots: int | None = None):
    """(a, b factored, noise, params) of P2 at Q^(0) with p = p_avg, paper settings."""
    params = load_params(ROOT / "params" / "paper.yaml")
    system = replace(resolve(params), irs_m=np.asarray(irs_m, dtype=float), irs_lx=lx, irs_lz=lz)
    uav = initial_trajectory(system, params.design.initial_trajectory)[1:]
    if n_slots is not None:
        uav = uav[np.linspace(0, len(uav) - 1, n_slots).round().astype(int)]
    samples = design_samples(system, params.design.jammer_samples, params.design.seed)
    a = np.sqrt(system.p_avg_w) * link_vectors(system, uav, system.gn_m)
    b = factored_link_vectors(system, uav, samples, np.sqrt(system.jammer_power_w))
    return a, b, np.full(len(uav), system.noise_w), params


def least_time(fn, repeats: int):
    best, out = np.inf, None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def mean_db(sinr) -> float:
    return float(np.mean(10 * np.log10(np.maximum(sinr, 1e-300))))


def row(name, seconds, sinr, n_slots):
    rate = np.mean(np.log2(1 + np.asarray(sinr)))
    return (f"  {name:<40} {seconds:9.2f} s  {1e3 * seconds / n_slots:8.1f} ms/slot  {mean_db(sinr):9.4f} dB  "
            f"{rate:8.4f} bit/s/Hz")


def bench_deployment(name, irs_m, args):
    a, b, noise, params = p2_instance(irs_m)
    n = len(a)
    a_n, b_n = a / np.sqrt(noise)[:, None], b.scaled(1.0 / np.sqrt(noise))
    bcd_settings, maxmin_settings = p2_settings(params.design, "bcd"), p2_settings(params.design, "maxmin")
    bcd, t_bcd = least_time(lambda: design_phases(a, b, noise, bcd_settings), args.repeats)
    mm, t_mm = least_time(lambda: design_phases(a, b, noise, maxmin_settings), args.repeats)
    refine, t_ref = least_time(lambda: design_maxmin_batched(a_n, b_n, bcd.theta), args.repeats)
    print(f"\n{name}: N = {n}, L = {a.shape[1] - 1}, T = {b.shape[1]}   (load average {os.getloadavg()[0]:.2f})")
    print(f"  {'method':<40} {'wall':>11}  {'':>15}  {'worst sample SINR':>12}  (mean over slots)")
    print(row("bcd (Algorithm 1, eq. 12)", t_bcd, 2 ** bcd.worst_sample_bps_hz - 1, n))
    print(row("maxmin batched (design_phases)", t_mm, 2 ** mm.worst_sample_bps_hz - 1, n))
    print(row("  of which the max-min refinement", t_ref, refine.worst_sinr, n)
          + f"  ({refine.iterations.mean():.0f} L-BFGS iterations a slot)")
    k = min(args.reference_slots, n)
    if k > 0:
        idx = np.linspace(0, n - 1, k).round().astype(int)
        t0 = time.perf_counter()
        _, ref_sinr = reference_maxmin(a_n[idx], b_n[idx].dense(), bcd.theta[idx])
        t_ref_slots = time.perf_counter() - t0
        print(row(f"maxmin per-slot reference ({k} slots)", t_ref_slots, ref_sinr, k)
              + f"  x{t_ref_slots / k / (t_ref / n):.0f} the batched refinement a slot")
        diff = np.log2(1 + refine.worst_sinr[idx]) - np.log2(1 + ref_sinr)
        print(f"  batched - reference on those slots: min {diff.min():+.2e}, mean {diff.mean():+.2e} bit/s/Hz")
    gap_slots = np.linspace(0, n - 1, min(args.gap_slots, n)).round().astype(int)
    for s in gap_slots:
        t0 = time.perf_counter()
        bound = maxmin_sdr_bound(a_n[s], b_n[s:s + 1], mm.s[s], MaxminBoundOptions(method="dual"))
        achieved = 2 ** mm.worst_sample_bps_hz[s] - 1
        print(f"  max-min SDR gap, slot {s:3d}: bound {bound.value_db:8.4f} dB - achieved "
              f"{10 * np.log10(achieved):8.4f} dB = {bound.gap_db(achieved):.4f} dB "
              f"({bound.solves} P2.5 solves, {time.perf_counter() - t0:.1f} s)")


def bench_ao(args):
    print("\nAlgorithm 2 (run_scheme, paper settings)")
    for name, irs in DEPLOYMENTS.items():
        walls = {}
        for method in ("bcd", "maxmin"):
            p = load_params(ROOT / "params" / "paper.yaml",
                            [f"design.p2_method={method}", f"scenario.irs.position_m=[{irs[0]},{irs[1]},{irs[2]}]"])
            t0 = time.perf_counter()
            run = run_scheme(p)
            walls[method] = time.perf_counter() - t0
            h = pd.DataFrame(run.result.history)
            print(f"  {name} {method:<7} wall {walls[method]:6.1f} s, AO iterations {len(h) - 1:2d}, "
                  f"P2 {h.time_p2_s.sum():5.1f} s, P3 {h.time_p3_s.sum():5.1f} s, "
                  f"evaluation {h.time_eval_s.sum():5.1f} s, "
                  f"objective {run.result.history[-1]['best_objective_bps_hz']:.4f} bit/s/Hz, "
                  f"SDR gap {run.result.sdr_gap_db:.4f} dB  (load {os.getloadavg()[0]:.2f})", flush=True)
        print(f"  {name}: maxmin / bcd wall = {walls['maxmin'] / walls['bcd']:.2f}")


def _traced(fn):
    """(result, wall s, peak traced memory MiB) of fn() (numpy's allocations are traced)."""
    tracemalloc.start()
    t0 = time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return out, wall, peak


def bench_large(args):
    n = args.large_slots
    a, b, noise, _ = p2_instance(DEPLOYMENTS["IRS-M"], 32, 32, n_slots=n)
    a_n, b_n = a / np.sqrt(noise)[:, None], b.scaled(1.0 / np.sqrt(noise))
    print(f"\nL = 1024 (32 x 32), IRS-M, T = {b.shape[1]}, {n} slots spread over Q^(0):")
    r, wall, peak = _traced(lambda: design_maxmin_batched(a_n, b_n, phases_of(aligned_unit_modulus(a_n))))
    print(f"  max-min refinement from the aligned phases: {wall:.2f} s ({1e3 * wall / n:.0f} ms a slot, "
          f"{r.iterations.mean():.0f} iterations), worst-sample SINR {mean_db(r.start_worst_sinr):.3f} -> "
          f"{mean_db(r.worst_sinr):.3f} dB (mean), peak memory {peak:.0f} MiB")
    # Not timed here: Algorithm 1 at this size. Its factored weighted matrix caches the (T, L^2)
    # sample outer products (16 GiB at T = 1000, L = 1024) and holds (N, L+1, L+1) matrices.


def bench_kernels(args):
    a, b, noise, params = p2_instance(DEPLOYMENTS["IRS-M"])
    n, t, m = b.shape
    a_n, b_n = a / np.sqrt(noise)[:, None], b.scaled(1.0 / np.sqrt(noise))
    theta = phases_of(aligned_unit_modulus(a_n))
    rows = np.arange(n)
    jammer = _Jammer(b_n, rows)
    beta = np.full(n, 64.0)
    _, t_eval = least_time(lambda: _smoothed(theta, a_n, jammer, rows, beta), max(args.repeats, 20))
    print(f"\nKernels at IRS-M, N = {n}, L = {m - 1}, T = {t}   (load average {os.getloadavg()[0]:.2f})")
    print(f"  smoothed min, value and gradient of all slots: {1e3 * t_eval:.2f} ms (least of {max(args.repeats, 20)})")
    fresh = lambda: FactoredJamming(b.f_mr, b.h_ru, b.h_mu, 1.0)            # noqa: E731 - an empty table cache
    _, t_table = least_time(lambda: fresh()._outer_products(), args.repeats)
    print(f"  outer-product table of B (T x L^2), computed once a run: {t_table:.2f} s (least of {args.repeats})")
    alpha = np.full((n, t), 1.0 / t)
    b.weighted_matrix(alpha)                                                   # the table, once
    _, t_matrix = least_time(lambda: b.weighted_matrix(alpha), args.repeats)
    print(f"  B of all slots from the table, one (N, T) x (T, L^2) product: {t_matrix:.2f} s (least of {args.repeats})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--deployments", nargs="*", default=list(DEPLOYMENTS), choices=list(DEPLOYMENTS))
    parser.add_argument("--repeats", type=int, default=2, help="runs of each fast method (least time)")
    parser.add_argument("--reference-slots", type=int, default=100, help="slots for the per-slot reference")
    parser.add_argument("--gap-slots", type=int, default=3, help="slots whose max-min SDR gap is computed")
    parser.add_argument("--ao", action="store_true", help="also time Algorithm 2 with bcd and maxmin")
    parser.add_argument("--large-slots", type=int, default=0, help="slots of the L = 1024 run (0: skip)")
    parser.add_argument("--kernels", action="store_true", help="only time the smoothed min and the outer-product table")
    args = parser.parse_args(argv)
    if args.kernels:
        bench_kernels(args)
        return 0
    for name in args.deployments:
        bench_deployment(name, DEPLOYMENTS[name], args)
    if args.large_slots > 0:
        bench_large(args)
    if args.ao:
        bench_ao(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
