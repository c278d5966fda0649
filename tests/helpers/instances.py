"""P2 test and benchmark instances built from the project's own channel model.

Line-of-sight instances use the paper's geometry (``params/paper.yaml``) through
:func:`irs_lib.model.gains.link_vectors`; i.i.d. Rayleigh instances are the hard case where the SDR
relaxation is not tight. Every generator takes a ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.model.gains import link_vectors
from irs_lib.model.system import System

PAPER_PARAMS = Path(__file__).resolve().parents[2] / "params" / "paper.yaml"   # the repository params folder


def paper_system(lx: int = 10, lz: int = 10, irs_m=(201.0, 100.0, 5.0), jammer_radius_m: float = 20.0) -> System:
    """The paper's system with an Lx x Lz IRS at irs_m (IRS-G by default)."""
    s = resolve(load_params(PAPER_PARAMS))
    return replace(s, irs_m=np.asarray(irs_m, dtype=float), irs_lx=int(lx), irs_lz=int(lz), jammer_radius_m=float(jammer_radius_m))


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
