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


def test_steering_phase_is_the_far_field_path_length_difference(paper):
    """eq. (8) against geometry, not against its own formula: element (ix, iz) sits at
    irs + d (ix, 0, iz); its exact distance d_l to a node differs from the reference element's d_0 by
    d_l - d_0 = -r_hat . p_l + e_l with |e_l| <= 2 |p_l|^2 / (2 R - |p_l|) (R = |node - irs|).
    The printed steering vector carries the phase +2 pi (d_l - d_0) / lambda up to that error: the
    conjugate of the path's own phase factor exp(-j 2 pi d_l / lambda) (the paper's convention, see
    docs/model.md), and the error bound shrinks as 1 / R."""
    _, s = paper
    rng = np.random.default_rng(8)
    ix, iz = element_indices(s.irs_lx, s.irs_lz)
    offsets = s.element_spacing_m * np.stack([ix, np.zeros_like(ix), iz], axis=-1).astype(float)   # (L, 3)
    p_norm = np.linalg.norm(offsets, axis=1)
    errors = []
    for radius_m in (1e3, 1e4, 1e5):
        for _ in range(5):
            v = rng.normal(size=3)
            v[1] = abs(v[1])                                    # the side the IRS faces
            node = s.irs_m + radius_m * v / np.linalg.norm(v)
            u = upa_steering(node, s.irs_m, s.irs_lx, s.irs_lz, s.element_spacing_m, s.wavelength_m)
            d_l = np.linalg.norm(node - (s.irs_m + offsets), axis=1)
            exact_phase = 2 * np.pi * (d_l - d_l[0]) / s.wavelength_m
            bound = 2 * np.pi / s.wavelength_m * 2 * p_norm**2 / (2 * radius_m - p_norm)
            deviation = np.abs(np.angle(u * np.exp(-1j * exact_phase)))
            assert np.all(deviation <= bound + 1e-9)
            errors.append(deviation.max())
    # the far-field error really is of the size the bound says, and falls with distance
    assert errors[0] > 1e-3 and max(errors[10:]) < max(errors[:5]) / 50
