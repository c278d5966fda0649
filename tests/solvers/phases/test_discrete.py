"""b-bit phases (irs_lib.solvers.phases.discrete): the alphabet, the discrete coordinate ascent against
exhaustive enumeration and the SDR bound, its monotonicity, b = 8 against the continuous design, and
design_phases with P2Settings.phase_bits.

The gaps asserted here were measured on these seeded instances (docs/p2_phases.md, "Discrete phases").
"""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.solvers.phases.algorithm1 import design_phases, jamming_weights, rounded_phase_design
from irs_lib.solvers.phases.bcd import solve_p23_bcd
from irs_lib.solvers.phases.discrete import (
    MAX_ENUMERATION_VECTORS,
    alphabet_indices,
    alphabet_vectors,
    discrete_coordinate_ascent,
    enumerate_p23,
    phase_alphabet_rad,
    quantise_phases_rad,
    solve_p23_discrete,
)
from irs_lib.solvers.phases.ipm import solve_p25_ipm
from irs_lib.solvers.phases.settings import P2Settings
from irs_lib.solvers.phases.unit_modulus import TWO_PI, phases_of, quadratic_form, ratio, signal_matrix
from tests.solvers.phases.tolerances import IPM_REL, ROUNDING_REL

ALPHABET_ATOL_RAD = 1e-12


def off_alphabet_rad(theta, bits):
    """Distance (radians, on the circle) of each phase to the nearest point of the b-bit alphabet."""
    step = TWO_PI / 2 ** bits
    r = np.mod(np.asarray(theta, dtype=float), step)
    return np.minimum(r, step - r)


def instance(rng, n_slots, n_elements, n_samples=6, jam_scale=0.8):
    """i.i.d. CN(0, 1) signal vectors a (N, M), jammer vectors b (N, T, M) scaled by jam_scale, weights
    of eq. (12) at random phases, B (N, M, M); noise 1."""
    m = n_elements + 1
    a = rng.normal(size=(n_slots, m)) + 1j * rng.normal(size=(n_slots, m))
    b = jam_scale * (rng.normal(size=(n_slots, n_samples, m)) + 1j * rng.normal(size=(n_slots, n_samples, m)))
    s = alphabet_vectors(rng.integers(0, 7, size=(n_slots, n_elements)), 3)
    alpha = jamming_weights(b, s)
    B = np.einsum("nt,nti,ntj->nij", alpha, np.conj(b), b)
    return a, b, B


def test_alphabet_and_rounding():
    for bits in range(1, 9):
        points = phase_alphabet_rad(bits)
        assert len(points) == 2 ** bits and points[0] == 0.0 and np.all(np.diff(points) > 0) and points[-1] < TWO_PI
        theta = np.random.default_rng(bits).uniform(-10.0, 10.0, 1000)
        q = quantise_phases_rad(theta, bits)
        assert np.all(np.isin(q, points))                                   # exactly alphabet values
        err = np.abs(np.angle(np.exp(1j * (theta - q))))
        assert err.max() <= np.pi / 2 ** bits + 1e-12                       # the nearest point
    with pytest.raises(ConfigError, match="1..8"):
        phase_alphabet_rad(9)
    with pytest.raises(ConfigError, match="1..8"):
        phase_alphabet_rad(0)


@pytest.mark.parametrize("bits", [1, 2, 3, 8])
def test_returned_phases_lie_on_the_alphabet(bits):
    a, _, B = instance(np.random.default_rng(10 + bits), 12, 9)
    c = solve_p23_bcd(a, B, 1.0)
    d = solve_p23_discrete(a, B, 1.0, c.s, bits)
    assert off_alphabet_rad(d.theta_rad, bits).max() <= ALPHABET_ATOL_RAD
    assert off_alphabet_rad(phases_of(d.s), bits).max() <= ALPHABET_ATOL_RAD
    assert np.all(d.s[:, -1] == 1.0) and np.allclose(np.abs(d.s), 1.0, rtol=0, atol=1e-15)
    assert np.all(d.converged)
    assert np.allclose(d.value, ratio(d.s, signal_matrix(a), B, 1.0), rtol=ROUNDING_REL, atol=0)


@pytest.mark.parametrize("bits", [1, 2, 4])
def test_coordinate_ascent_is_monotone_and_never_below_rounding(bits):
    """Sweep by sweep (a run capped at k sweeps is the state after k sweeps), the ratio never decreases,
    and the first state is the rounded continuous solution."""
    a, _, B = instance(np.random.default_rng(20 + bits), 30, 12)
    c = solve_p23_bcd(a, B, 1.0)
    k0 = alphabet_indices(phases_of(c.s), bits)
    rounded = ratio(alphabet_vectors(k0, bits), signal_matrix(a), B, 1.0)
    previous = rounded
    moved_once = False
    for n_sweeps in range(1, 12):
        value = discrete_coordinate_ascent(a, B, 1.0, k0, bits, max_sweeps=n_sweeps).value
        assert np.all(value >= previous * (1.0 - ROUNDING_REL))
        moved_once |= bool(np.any(value > previous * (1.0 + 1e-6)))
        previous = value
    assert moved_once                                       # the check can fail: the ascent does move
    final = solve_p23_discrete(a, B, 1.0, c.s, bits)
    assert np.all(final.value >= rounded * (1.0 - ROUNDING_REL))
    assert np.all(final.converged)


def test_enumeration_refuses_large_problems():
    rng = np.random.default_rng(0)
    a, _, B = instance(rng, 1, 9)
    assert 4 ** 9 > MAX_ENUMERATION_VECTORS
    with pytest.raises(ConfigError, match="exceeds"):
        enumerate_p23(a[0], B[0], 1.0, 2)
    a, _, B = instance(rng, 1, 8)
    k, value = enumerate_p23(a[0], B[0], 1.0, 2)          # 4^8 = 65536: allowed
    assert value == pytest.approx(ratio(alphabet_vectors(k, 2), signal_matrix(a[0]), B[0], 1.0), rel=1e-12)


def test_coordinate_ascent_against_enumeration_and_the_sdr_bound():
    """L = 2..6, b = 1 and 2, 20 seeded i.i.d. instances each (200 in all, jamming at 0.8 of the signal's
    scale: strong, phase-dependent). Never above the exact optimum, which is never above the SDR value
    (P2.5, the structured IPM: a certified dual bound, IPM_REL relative). Measured on these instances:
    the ascent hits the exact optimum on 157 of 200 (78.5 %), its ratio to the optimum (linear SINR) has
    mean 0.9545 and minimum 0.411; rounding alone hits 98 (49 %), mean 0.829, minimum 0.036. The asserted
    floors are those measurements, rounded down in the last digit. The ascent stops at a point that no
    single element can improve, not at the optimum: on these small, strongly jammed instances that local
    optimum can be far below it."""
    rng = np.random.default_rng(2024)
    got, rounded_share = [], []
    for n_elements in range(2, 7):
        for bits in (1, 2):
            for _ in range(20):
                a, _, B = instance(rng, 1, n_elements)
                c = solve_p23_bcd(a, B, 1.0)
                d = solve_p23_discrete(a, B, 1.0, c.s, bits)
                _, best = enumerate_p23(a[0], B[0], 1.0, bits)
                bound = solve_p25_ipm(signal_matrix(a[0]), B[0], 1.0).value
                assert d.value[0] <= best * (1.0 + ROUNDING_REL)
                assert best <= bound * (1.0 + IPM_REL)
                assert d.value[0] <= bound * (1.0 + IPM_REL)
                got.append(d.value[0] / best)
                q = ratio(alphabet_vectors(alphabet_indices(phases_of(c.s), bits), bits), signal_matrix(a), B, 1.0)
                rounded_share.append(q[0] / best)
    got, rounded_share = np.array(got), np.array(rounded_share)
    assert np.all(got >= rounded_share * (1.0 - ROUNDING_REL))
    print(f"exact {np.sum(got > 1 - 1e-9)} / {len(got)}, mean {got.mean():.4f}, min {got.min():.4f}; rounding: "
          f"exact {np.sum(rounded_share > 1 - 1e-9)}, mean {rounded_share.mean():.4f}, min {rounded_share.min():.4f}")
    assert np.sum(got > 1.0 - 1e-9) >= 157
    assert got.mean() >= 0.954
    assert got.min() >= 0.41


def test_eight_bits_approach_the_continuous_design():
    """With b bits every phase of the rounded continuous solution s is off by at most pi / 2^b, so each
    element's term moves by at most eps = |e^{j pi / 2^b} - 1| = 2 sin(pi / 2^(b+1)) times its modulus:
    |a @ s_q| >= |a @ s| - eps sum_l |a_l| and, by the triangle inequality in the alpha-weighted l2 norm over
    the samples, sqrt(s_q^H B s_q) <= sqrt(s^H B s) + eps sqrt(sum_t alpha_t (sum_l |b_tl|)^2). The discrete
    ascent is never below the rounded point, so its ratio is at least the resulting first-order bound
    (asserted per slot; it allows a relative loss of up to 0.04, 0.10, 0.24 at L = 4, 16, 100 here).

    The loss itself is second order: the continuous point is stationary in every phase, and a rounding error
    uniform on [-pi/256, pi/256] has mean square (pi/256)^2 / 3 = 5.0e-5, the relative loss of a slot whose
    SINR is dominated by the co-phased signal (1 - E cos(delta)^2 to first order in that). Measured at b = 8
    on these instances: a relative SINR loss against the continuous coordinate ascent of at most 6.4e-5,
    1.1e-4, 2.08e-4 at L = 4, 16, 100 (the jamming term amplifies it); asserted: at most 2.1e-4. At the
    paper's start (params/paper.yaml: IRS-G, L = 100, N = 100, T = 1000, the initial trajectory, p = p_avg)
    design_phases with phase_bits 8 was within 2.0e-5 of the continuous design on every slot."""
    rng = np.random.default_rng(8)
    worst = []
    for n_elements in (4, 16, 100):
        a, b, _ = instance(rng, 8, n_elements, n_samples=10, jam_scale=0.3)
        s0 = alphabet_vectors(rng.integers(0, 7, size=(8, n_elements)), 3)
        alpha = jamming_weights(b, s0)
        B = np.einsum("nt,nti,ntj->nij", alpha, np.conj(b), b)
        c = solve_p23_bcd(a, B, 1.0)
        d = solve_p23_discrete(a, B, 1.0, c.s, 8)
        eps = 2.0 * np.sin(np.pi / 2 ** 9)
        signal = np.maximum(np.abs(np.sum(a * c.s, axis=1)) - eps * np.abs(a[:, :-1]).sum(axis=1), 0.0)
        jam_spread = np.sqrt(np.sum(alpha * np.abs(b[:, :, :-1]).sum(axis=2) ** 2, axis=1))
        jam = np.sqrt(quadratic_form(c.s, B)) + eps * jam_spread
        lower = signal ** 2 / (jam ** 2 + 1.0)
        assert np.all(d.value >= lower * (1.0 - ROUNDING_REL))
        rel = 1.0 - d.value / c.value
        print(n_elements, f"measured relative loss {rel.max():.2e}, bound {(1 - lower / c.value).max():.2e}")
        worst.append(rel.max())
    assert max(worst) <= 2.1e-4


def _random_design_data(rng, n_slots=16, n_elements=6, n_samples=8):
    m = n_elements + 1
    a = rng.normal(size=(n_slots, m)) + 1j * rng.normal(size=(n_slots, m))
    b = 0.5 * (rng.normal(size=(n_slots, n_samples, m)) + 1j * rng.normal(size=(n_slots, n_samples, m)))
    return a * 1e-5, b * 1e-5, np.full(n_slots, 1e-10)


@pytest.mark.parametrize("method", ["bcd", pytest.param("sdr_fast", marks=pytest.mark.slow)])   # sdr_fast: 4 s
def test_design_phases_with_bits(method):
    """design_phases with phase_bits: theta exactly on the alphabet, the continuous design (same settings
    without bits) as its start, the same weights, never below that design rounded (same alpha), and the SDR
    bound of the checked slots (the first and the last of 8) above both."""
    a, b, noise = _random_design_data(np.random.default_rng(5), n_slots=8)
    cont = design_phases(a, b, noise, P2Settings(method=method, sdr_slots=(0, 7)))
    disc = design_phases(a, b, noise, P2Settings(method=method, sdr_slots=(0, 7), phase_bits=2))
    assert cont.phase_bits is None and cont.continuous_objective_bps_hz is None
    assert off_alphabet_rad(disc.theta, 2).max() <= ALPHABET_ATOL_RAD
    assert np.array_equal(disc.continuous_objective_bps_hz, cont.objective_bps_hz)
    assert np.array_equal(disc.alpha, cont.alpha)
    rounded = rounded_phase_design(a, b, noise, cont, 2)
    assert off_alphabet_rad(rounded.theta, 2).max() <= ALPHABET_ATOL_RAD
    assert np.all(disc.objective_bps_hz >= rounded.objective_bps_hz - 1e-12)
    bounds = disc.sdr_bound_bps_hz[[0, 7]]
    sinr_bound = (2.0 ** bounds - 1.0) * (1.0 + IPM_REL)
    assert np.all(2.0 ** disc.objective_bps_hz[[0, 7]] - 1.0 <= sinr_bound)
    assert np.all(2.0 ** rounded.objective_bps_hz[[0, 7]] - 1.0 <= sinr_bound)


def test_settings_refuse_bits_without_a_discrete_counterpart():
    for method in ("maxmin", "align", "random"):
        with pytest.raises(ConfigError, match="phase_bits"):
            P2Settings(method=method, phase_bits=2)
    for bad in (0, 9, 2.0, True):
        with pytest.raises(ConfigError, match="1..8"):
            P2Settings(phase_bits=bad)
    assert P2Settings(phase_bits=np.int64(3)).phase_bits == 3
