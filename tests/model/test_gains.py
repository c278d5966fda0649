from dataclasses import replace

import numpy as np

from irs_lib.model.channels import irs_channel, los_channel
from irs_lib.model.gains import (
    aligned_phases,
    channel_gain,
    link_vectors,
    received_amplitude,
    signal_gain,
    unit_modulus_vector,
)


def _uav(rng, n):
    xy = rng.uniform([0, 0], [400, 200], size=(n, 2))
    return np.column_stack([xy, np.full(n, 100.0)])


def test_gain_matches_the_paper_expression(paper, rng):
    _, s = paper
    uav = _uav(rng, 6)
    theta = rng.uniform(0, 2 * np.pi, size=(6, s.n_elements))
    jam = s.jammer_center_m + rng.uniform(-10, 10, size=(4, 3)) * [1, 1, 0]
    for tx in (s.gn_m, *jam):
        g = channel_gain(s, uav, theta, tx[None, :])[:, 0]
        for n in range(6):
            h_direct = los_channel(tx, uav[n], s.rho, s.wavelength_m)
            h_xr = irs_channel(tx, s)
            h_ru = irs_channel(uav[n], s)
            ref = abs(h_direct + h_xr.conj() @ np.diag(np.exp(1j * theta[n])) @ h_ru) ** 2   # eq. (9)-(10)
            assert np.isclose(g[n], ref, rtol=1e-12)


def test_shared_paired_and_vector_forms_agree(paper, rng):
    _, s = paper
    uav = _uav(rng, 5)
    theta = rng.uniform(0, 2 * np.pi, size=(5, s.n_elements))
    jam = s.jammer_center_m + rng.uniform(-10, 10, size=(3, 3))
    shared = received_amplitude(s, uav, theta, jam)                             # (N, M) via matmul
    paired = received_amplitude(s, uav, theta, np.broadcast_to(jam, (5, 3, 3)))  # (N, K) per slot
    w = link_vectors(s, uav, jam)
    vec = np.sum(w * unit_modulus_vector(theta)[:, None, :], axis=-1)
    assert np.allclose(shared, paired) and np.allclose(shared, vec)


def test_aligned_phases_give_the_coherent_sum(paper, rng):
    _, s = paper
    uav = _uav(rng, 8)
    w = link_vectors(s, uav, s.gn_m)
    theta = aligned_phases(w)
    g0 = signal_gain(s, uav, theta)
    assert np.allclose(np.sqrt(g0), np.abs(w).sum(axis=1), rtol=1e-12)
    # any other phases do no better
    other = signal_gain(s, uav, rng.uniform(0, 2 * np.pi, size=theta.shape))
    assert np.all(other <= g0 * (1 + 1e-12))


def test_without_irs_the_model_is_the_direct_link(paper, rng):
    _, s = paper
    no = replace(s, irs_m=None, irs_lx=0, irs_lz=0)
    uav = _uav(rng, 4)
    g = signal_gain(no, uav, np.zeros((4, 0)))
    d = np.linalg.norm(uav - s.gn_m, axis=1)
    assert np.allclose(g, s.rho / d**2)
    assert link_vectors(no, uav, s.gn_m).shape == (4, 1)
