"""The exact spherical-wave channel: the layout of eq. (8), the far-field limit, and the near field
of the paper's IRS-G deployment."""

from dataclasses import replace

import numpy as np

from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.channels import element_indices, irs_channel
from irs_lib.model.exact import element_positions, exact_irs_channel
from irs_lib.model.gains import aligned_phases, channel_gain, link_vectors, signal_gain
from tests.conftest import IRS_G

GN = np.array([200.0, 100.0, 0.0])


def _scaled(s, scale):
    """Every node's position relative to the IRS times ``scale`` (the array itself unchanged)."""
    def move(p):
        return s.irs_m + (np.asarray(p, dtype=float) - s.irs_m) * scale
    return replace(s, gn_m=move(s.gn_m), jammer_center_m=move(s.jammer_center_m)), move


def test_elements_sit_where_eq_8_puts_them(paper):
    _, s = paper
    pos = element_positions(s)
    ix, iz = element_indices(s.irs_lx, s.irs_lz)
    assert pos.shape == (s.n_elements, 3)
    assert np.allclose(pos[0], s.irs_m)                                   # the reference element
    assert np.allclose(pos, s.irs_m - s.element_spacing_m * np.stack([ix, 0 * ix, iz], axis=-1))
    # each element's channel is eq. (6) over its own distance
    node = np.array([120.0, 30.0, 100.0])
    d = np.linalg.norm(node - pos, axis=1)
    h = exact_irs_channel(node, s)
    assert np.allclose(np.abs(h), np.sqrt(s.rho) / d)
    assert np.allclose(h, np.sqrt(s.rho) / d * np.exp(-2j * np.pi * d / s.wavelength_m))
    assert exact_irs_channel(np.zeros((4, 3)), replace(s, irs_m=None, irs_lx=0, irs_lz=0)).shape == (4, 0)


def test_far_field_limit_of_the_channel_is_first_order(paper):
    """|h_sph,l / h_ff,l - 1| <= |o_l| / (R - |o_l|) + k0 2 |o_l|^2 / (2 R - |o_l|) (amplitude, then the
    second-order phase), so the deviation falls like 1 / R: tenfold per decade of distance."""
    _, s = paper
    o = np.linalg.norm(element_positions(s) - s.irs_m, axis=1)
    k0 = 2 * np.pi / s.wavelength_m
    devs = []
    for scale in (1.0, 10.0, 1e2, 1e3, 1e4):
        sc, _ = _scaled(s, scale)
        R = np.linalg.norm(sc.gn_m - s.irs_m)
        dev = np.abs(exact_irs_channel(sc.gn_m, sc) / irs_channel(sc.gn_m, sc) - 1.0)
        assert np.all(dev <= o / (R - o) + k0 * 2 * o**2 / (2 * R - o) + 1e-12)
        devs.append(dev.max())
    assert devs[0] > 1.0                                       # 5.1 m from the GN: not a plane wave at all
    assert 9.0 < devs[3] / devs[4] < 11.0 and devs[3] < 1e-2


def test_gains_equal_the_far_field_ones_when_every_distance_is_scaled_by_1e3(paper, rng):
    """The interface of the far-field gains: signal gain and jamming gains of one design agree to
    1e-6 relative once every node is 10^3 times farther from the IRS (GN, UAV, jammers)."""
    _, s = paper
    sc, move = _scaled(s, 1e3)
    uav = move(np.column_stack([rng.uniform(0, 400, 5), rng.uniform(0, 200, 5), np.full(5, 100.0)]))
    theta = aligned_phases(link_vectors(sc, uav, sc.gn_m))
    jam = move(s.jammer_center_m + rng.uniform(-15, 15, size=(7, 3)) * [1, 1, 0])
    ex = with_channel_model(sc, "exact")
    for ff, sp in ((signal_gain(sc, uav, theta), signal_gain(ex, uav, theta)),
                   (channel_gain(sc, uav, theta, jam), channel_gain(ex, uav, theta, jam))):
        assert np.max(np.abs(sp / ff - 1.0)) < 1e-6
    # at the paper's distances the same design's gains differ
    theta1 = aligned_phases(link_vectors(s, uav / 1e3, s.gn_m))
    ratio = signal_gain(with_channel_model(s, "exact"), uav / 1e3, theta1) / signal_gain(s, uav / 1e3, theta1)
    assert np.max(np.abs(ratio - 1)) > 1e-3


def test_near_field_of_irs_g_differs_measurably(paper):
    """IRS-G at (201, 100, 5), GN at (200, 100, 0): 5.10 m apart, inside the Fraunhofer distance."""
    _, s = paper
    assert np.allclose(s.irs_m, IRS_G) and np.allclose(s.gn_m, GN)
    h_ff, h_sp = irs_channel(s.gn_m, s), exact_irs_channel(s.gn_m, s)
    phase_err = np.abs(np.angle(h_sp / h_ff))
    assert phase_err.max() > 2.5                                         # rad (docs/model.md: 2.99)
    # the reflected GN amplitude the elements can add coherently: sum_l 1/d_l against L/d_gr
    ratio = np.abs(h_sp).sum() / np.abs(h_ff).sum()
    assert 1.2 < ratio < 1.3                                             # docs/model.md: 1.25
    # the best signal gain above the GN (aligned phases of each model)
    uav = np.array([[200.0, 100.0, 100.0]])
    g_ff = np.abs(link_vectors(s, uav, s.gn_m)).sum(axis=1) ** 2
    ex = with_channel_model(s, "exact")
    g_sp = np.abs(link_vectors(ex, uav, s.gn_m)).sum(axis=1) ** 2
    assert g_sp[0] / g_ff[0] > 1.02
    # a far-field design loses coherence under the exact channel
    theta = aligned_phases(link_vectors(s, uav, s.gn_m))
    assert signal_gain(ex, uav, theta)[0] < g_sp[0] * 0.99
