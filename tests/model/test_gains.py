from dataclasses import replace

import numpy as np

from irs_lib.model.channels import irs_channel, los_channel
from irs_lib.model.gains import (
    aligned_phases,
    channel_gain,
    link_vectors,
    phases_for_convention,
    received_amplitude,
    signal_gain,
    unit_modulus_vector,
)
from tests.conftest import IRS_M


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


def test_physical_convention_has_the_same_signal_only_optimum(paper, rng):
    """Without a jammer the phases absorb the conjugate: theta_phys = theta - 2 arg h_gr gives the same
    g0 for every theta, and the aligned-phase optimum (sum |w_l|)^2 is the same."""
    _, s = paper
    phys = replace(s, cascade_convention="physical")
    uav = _uav(rng, 6)
    h_gr_arg = np.angle(irs_channel(s.gn_m, s))                                     # (L,)
    theta = rng.uniform(0, 2 * np.pi, size=(6, s.n_elements))
    assert np.allclose(signal_gain(phys, uav, theta - 2 * h_gr_arg), signal_gain(s, uav, theta), rtol=1e-12)
    mapped = phases_for_convention(s, theta, "physical")
    assert np.allclose(signal_gain(phys, uav, mapped), signal_gain(s, uav, theta), rtol=1e-12)
    assert np.allclose(np.exp(1j * phases_for_convention(phys, mapped, "paper")), np.exp(1j * theta))
    assert np.allclose(phases_for_convention(s, theta, "paper"), np.mod(theta, 2 * np.pi))
    w_paper, w_phys = link_vectors(s, uav, s.gn_m), link_vectors(phys, uav, s.gn_m)
    best_paper = signal_gain(s, uav, aligned_phases(w_paper))
    best_phys = signal_gain(phys, uav, aligned_phases(w_phys))
    assert np.allclose(best_phys, best_paper, rtol=1e-12)
    assert np.allclose(np.sqrt(best_phys), np.abs(w_phys).sum(axis=1), rtol=1e-12)
    # the vectors differ (the reflected GN phases do), only their moduli coincide
    assert not np.allclose(w_paper, w_phys)
    assert np.allclose(np.abs(w_paper), np.abs(w_phys))


def test_physical_convention_changes_the_jamming_gain_of_a_fixed_design(paper, rng):
    """The same design (phases mapped so that g0 is unchanged) sees a different jamming gain: the
    rotation 2 (arg h_mr,l - arg h_gr,l) varies across elements."""
    _, s0 = paper
    s = replace(s0, irs_m=np.array(IRS_M))
    phys = replace(s, cascade_convention="physical")
    uav = _uav(rng, 6)
    theta = aligned_phases(link_vectors(s, uav, s.gn_m))
    theta_phys = theta - 2 * np.angle(irs_channel(s.gn_m, s))
    assert np.allclose(signal_gain(phys, uav, theta_phys), signal_gain(s, uav, theta), rtol=1e-12)
    jam = s.jammer_center_m + np.array([[0.0, 0.0, 0.0], [5.0, -3.0, 2.0], [-8.0, 4.0, 1.0]])
    g_paper = channel_gain(s, uav, theta, jam)
    g_phys = channel_gain(phys, uav, theta_phys, jam)
    assert np.max(np.abs(g_phys / g_paper - 1.0)) > 0.05
    # and the physical form is h_xr^T Gamma h_ru, element by element
    for n in range(2):
        h_xr, h_ru = irs_channel(jam[1], s), irs_channel(uav[n], s)
        ref = abs(los_channel(jam[1], uav[n], s.rho, s.wavelength_m)
                  + h_xr @ np.diag(np.exp(1j * theta_phys[n])) @ h_ru) ** 2
        assert np.isclose(g_phys[n, 1], ref, rtol=1e-12)


def test_unknown_convention_or_channel_model_is_refused(paper, rng):
    import pytest

    from irs_lib.core.errors import ConfigError

    _, s = paper
    uav = _uav(rng, 2)
    with pytest.raises(ConfigError, match="cascade_convention"):
        link_vectors(replace(s, cascade_convention="mirror"), uav, s.gn_m)
    with pytest.raises(ConfigError, match="channel_model"):
        signal_gain(replace(s, channel_model="near"), uav, np.zeros((2, s.n_elements)))
