import numpy as np

from irs_lib.model.channels import (
    element_indices,
    irs_channel,
    los_channel,
    upa_steering,
)


def test_los_amplitude_is_sqrt_rho_over_distance(paper, rng):
    _, s = paper
    tx = rng.uniform(-300, 300, size=(50, 3))
    rx = rng.uniform(-300, 300, size=(50, 3))
    h = los_channel(tx, rx, s.rho, s.wavelength_m)
    d = np.linalg.norm(tx - rx, axis=1)
    assert np.allclose(np.abs(h), np.sqrt(s.rho) / d)
    assert np.allclose(np.angle(h * np.exp(2j * np.pi * d / s.wavelength_m)), 0.0, atol=1e-9)
    # reciprocity
    assert np.allclose(h, los_channel(rx, tx, s.rho, s.wavelength_m))


def test_steering_is_unit_modulus_and_kronecker_ordered(paper, rng):
    _, s = paper
    node = np.array([120.0, 30.0, 100.0])
    a = upa_steering(node, s.irs_m, s.irs_lx, s.irs_lz, s.element_spacing_m, s.wavelength_m)
    assert a.shape == (s.irs_lx * s.irs_lz,)
    assert np.allclose(np.abs(a), 1.0)
    rel = node - s.irs_m
    dist = np.linalg.norm(rel)
    k = 2 * np.pi * s.element_spacing_m / s.wavelength_m
    ux = np.exp(-1j * k * np.arange(s.irs_lx) * rel[0] / dist)
    uz = np.exp(-1j * k * np.arange(s.irs_lz) * rel[2] / dist)
    assert np.allclose(a, np.kron(ux, uz))
    ix, iz = element_indices(3, 4)
    assert list(ix[:5]) == [0, 0, 0, 0, 1] and list(iz[:5]) == [0, 1, 2, 3, 0]


def test_broadside_node_sees_equal_phases(paper):
    _, s = paper
    # a node straight along +y from the IRS: phi_x = phi_z = 0
    node = s.irs_m + np.array([0.0, 80.0, 0.0])
    a = upa_steering(node, s.irs_m, s.irs_lx, s.irs_lz, s.element_spacing_m, s.wavelength_m)
    assert np.allclose(a, 1.0)


def test_irs_channel_amplitude_and_no_irs(paper, smoke):
    _, s = paper
    node = np.array([[0.0, 0.0, 100.0], [400.0, 200.0, 100.0]])
    h = irs_channel(node, s)
    d = np.linalg.norm(node - s.irs_m, axis=1)
    assert h.shape == (2, s.n_elements)
    assert np.allclose(np.abs(h), (np.sqrt(s.rho) / d)[:, None])
    from dataclasses import replace

    no = replace(s, irs_m=None, irs_lx=0, irs_lz=0)
    assert irs_channel(node, no).shape == (2, 0)
