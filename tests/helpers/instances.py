"""P2 test and benchmark instances built from the project's own channel model.

Line-of-sight instances use the paper's geometry (``params/paper.yaml``) through
:func:`irs_lib.model.gains.link_vectors`; i.i.d. Rayleigh instances are the hard case where the SDR
relaxation is not tight. Every generator takes a ``numpy.random.Generator``.
"""

from __future__ import annotations

import ctypes
import glob
import importlib
import os
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.model.gains import link_vectors
from irs_lib.model.system import System

# the two deployments of the paper and a few UAV positions (x, y) at the flight height, metres
IRS_G_M = np.array([201.0, 100.0, 5.0])
IRS_M_M = np.array([251.0, 50.0, 5.0])
UAV_XY_M = np.array([[200.0, 100.0], [150.0, 60.0], [300.0, 150.0], [250.0, 50.0], [100.0, 180.0]])

PAPER_PARAMS = Path(__file__).resolve().parents[2] / "params" / "paper.yaml"   # the repository params folder


def paper_system(lx: int = 10, lz: int = 10, irs_m=(201.0, 100.0, 5.0), jammer_radius_m: float = 20.0) -> System:
    """The paper's system with an Lx x Lz IRS at irs_m (IRS-G by default)."""
    s = resolve(load_params(PAPER_PARAMS))
    return replace(s, irs_m=np.asarray(irs_m, dtype=float), irs_lx=int(lx), irs_lz=int(lz),
                   jammer_radius_m=float(jammer_radius_m))


def jammer_ball_samples(system: System, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Positions uniform in the ball of radius D_m around the jammer's centre, shape + (3,) metres."""
    n = int(np.prod(shape))
    direction = rng.standard_normal((n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = system.jammer_radius_m * rng.random(n) ** (1.0 / 3.0)
    return (system.jammer_center_m + radius[:, None] * direction).reshape(tuple(shape) + (3,))


def los_p2_instance(system: System, uav_m: np.ndarray, jammers_m: np.ndarray, p_w: float = 1.0, p_jam_w: float = 1.0):
    """(a (N, L+1), b (N, T, L+1), noise_w (N,)) of P2 for UAV positions (N, 3) and jammers (N, T, 3) or (T, 3)."""
    uav = np.asarray(uav_m, dtype=float)
    a = np.sqrt(p_w) * link_vectors(system, uav, system.gn_m)
    b = np.sqrt(p_jam_w) * link_vectors(system, uav, np.asarray(jammers_m, dtype=float))
    return a, b, np.full(len(uav), system.noise_w)


def rayleigh_p2_instance(rng: np.random.Generator, n_slots: int, n_elements: int, n_samples: int,
                         amplitude: float = 1.0, jam_scale: float = 1.0, noise_w: float = 1.0):
    """i.i.d. CN(0, amplitude^2) signal and jammer vectors: (a (N, L+1), b (N, T, L+1), noise_w (N,))."""
    m = n_elements + 1
    cn = lambda shape: (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)  # noqa: E731
    a = amplitude * cn((n_slots, m))
    b = jam_scale * amplitude * cn((n_slots, n_samples, m))
    return a, b, np.full(n_slots, noise_w)


SIGNAL_POWER_W = 1.0
JAMMER_POWER_W = 1.0


def _weighted_gram(b: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """sum_t w_t conj(b_t) b_t^T for b (T, n), w (T,) -> (n, n) Hermitian PSD."""
    return np.einsum("t,ti,tj->ij", weights, np.conj(b), b)


def los_instance(L: int, rng: np.random.Generator, T: int = 20):
    """Line-of-sight P2.5 data of one slot: the paper's IRS-G geometry (paper_system above), the UAV at a
    random point of the straight path q0 -> qN, T jammer positions uniform in the 20 m ball.

    L must be a perfect square (Lx = Lz = sqrt(L)). Returns (A, B, noise): A = p conj(a) a^T and
    B (n, n) complex in W, n = L + 1, noise in W.
    """
    side = int(round(np.sqrt(L)))
    if side * side != L:
        raise ValueError(f"L = {L} is not a perfect square")
    system = paper_system(side, side)
    uav = system.q_start_m + rng.random() * (system.q_end_m - system.q_start_m)
    a, b, noise = los_p2_instance(system, uav[None, :], jammer_ball_samples(system, (1, T), rng), SIGNAL_POWER_W,
                                  JAMMER_POWER_W)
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
