from dataclasses import replace

import numpy as np
import pytest

from irs_lib.model import jamming_samples
from irs_lib.model.gains import factored_link_vectors, link_vectors
from irs_lib.model.jammer import design_samples
from irs_lib.solvers.phases.algorithm1 import (
    design_phases,
    sample_powers,
    weighted_jamming_matrix,
)
from irs_lib.solvers.phases.bcd import bcd_maximise_ratio
from irs_lib.solvers.phases.settings import P2Settings
from irs_lib.solvers.phases.unit_modulus import aligned_unit_modulus, quadratic_form
from tests.conftest import IRS_M, system_for


def _data(rng, n=6, t=30):
    _, s = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.irs.lx=3", "scenario.irs.lz=2")
    uav = np.column_stack([rng.uniform(0, 400, n), rng.uniform(0, 200, n), np.full(n, 100.0)])
    samples = design_samples(s, t, 1)
    return s, uav, samples


@pytest.mark.parametrize("convention", ["paper", "physical"])
def test_factored_form_equals_the_explicit_vectors(rng, convention):
    s, uav, samples = _data(rng)
    s = replace(s, cascade_convention=convention)
    dense = 3.0 * link_vectors(s, uav, samples)
    fac = factored_link_vectors(s, uav, samples, 3.0)
    assert fac.shape == dense.shape
    assert np.allclose(fac.dense(), dense, rtol=1e-13, atol=0)
    sv = np.exp(1j * rng.uniform(0, 2 * np.pi, size=(len(uav), dense.shape[2])))
    assert np.allclose(sample_powers(fac, sv), sample_powers(dense, sv), rtol=1e-12)
    alpha = rng.uniform(size=dense.shape[:2])
    assert np.allclose(weighted_jamming_matrix(fac, alpha), weighted_jamming_matrix(dense, alpha),
                       rtol=1e-12, atol=1e-30)
    idx = np.array([4, 1])
    assert np.allclose(fac[idx].dense(), dense[idx])


def test_design_is_the_same_with_either_form(rng):
    s, uav, samples = _data(rng)
    a = link_vectors(s, uav, s.gn_m)
    dense = np.sqrt(s.jammer_power_w) * link_vectors(s, uav, samples)
    fac = factored_link_vectors(s, uav, samples, np.sqrt(s.jammer_power_w))
    noise = np.full(len(uav), s.noise_w)
    for method in ("bcd", "maxmin"):
        d1 = design_phases(a, dense, noise, P2Settings(method=method), rng=np.random.default_rng(0))
        d2 = design_phases(a, fac, noise, P2Settings(method=method), rng=np.random.default_rng(0))
        assert np.allclose(d1.objective_bps_hz, d2.objective_bps_hz, rtol=1e-9)
        assert np.allclose(d1.worst_sample_bps_hz, d2.worst_sample_bps_hz, rtol=1e-9)


def _factored(rng, n=6, t=30):
    s, uav, samples = _data(rng, n, t)
    fac = factored_link_vectors(s, uav, samples, 3.0)
    alpha = rng.uniform(size=fac.shape[:2])
    return fac, alpha / alpha.sum(axis=1, keepdims=True)


def test_weighted_matrix_without_the_outer_product_table(rng, monkeypatch):
    """Above the budget the Gram matrices come from per-slot products: the same B (to rounding)."""
    fac, alpha = _factored(rng)
    assert fac.explicit_fits
    table = fac.weighted_matrix(alpha)
    monkeypatch.setattr(jamming_samples, "CHUNK_BUDGET_BYTES", 0)
    assert not fac.explicit_fits
    assert np.allclose(fac.weighted_matrix(alpha), table, rtol=1e-12, atol=1e-30)
    assert np.allclose(table, weighted_jamming_matrix(fac.dense(), alpha), rtol=1e-12, atol=1e-30)


def test_weighted_operator_equals_the_explicit_matrix(rng):
    """WeightedJamming: diagonal, quadratic form and the coordinates of B s after element moves."""
    fac, alpha = _factored(rng)
    B = fac.weighted_matrix(alpha)
    op = fac.weighted(alpha)
    m = B.shape[-1]
    s = np.exp(1j * rng.uniform(0, 2 * np.pi, (len(B), m)))
    s[:, -1] = 1.0
    assert op.shape == B.shape
    assert np.allclose(op.diagonal(), np.real(np.diagonal(B, axis1=1, axis2=2)), rtol=1e-12)
    assert np.allclose(op.quadratic_form(s), quadratic_form(s, B), rtol=1e-12)
    assert np.allclose(op.start(s), quadratic_form(s, B), rtol=1e-12)
    for element in (0, 3, 1):
        assert np.allclose(op.coordinate(element), np.conj(np.einsum("nij,nj->ni", B, s)[:, element]), rtol=1e-11)
        delta = np.exp(1j * rng.uniform(0, 2 * np.pi, len(B))) - s[:, element]
        op.move(element, delta)
        s[:, element] += delta
    assert np.allclose(op.coordinate(2), np.conj(np.einsum("nij,nj->ni", B, s)[:, 2]), rtol=1e-11)


def test_coordinate_ascent_with_the_operator_equals_the_explicit_one(rng):
    """The same start: the same ascent with B as an operator (to rounding); noise-normalised scale
    (jamming comparable with the noise)."""
    s, uav, samples = _data(rng)
    fac = factored_link_vectors(s, uav, samples, 1e6)
    alpha = rng.dirichlet(np.ones(fac.shape[1]), size=len(uav))
    a = 1e6 * link_vectors(s, uav, s.gn_m)
    s0 = aligned_unit_modulus(a)
    r1 = bcd_maximise_ratio(a, fac.weighted_matrix(alpha), 1.0, s0)
    r2 = bcd_maximise_ratio(a, fac.weighted(alpha), 1.0, s0)
    assert np.array_equal(r1.sweeps, r2.sweeps)
    assert np.allclose(r1.value, r2.value, rtol=1e-10)
    assert np.allclose(r1.s, r2.s, rtol=0, atol=1e-7)


def test_design_is_the_same_with_b_as_an_operator(rng, monkeypatch):
    """Algorithm 1 with B as an operator (no eigenvector start) reaches the explicit design's value."""
    s, uav, samples = _data(rng)
    a = link_vectors(s, uav, s.gn_m)
    fac = factored_link_vectors(s, uav, samples, np.sqrt(s.jammer_power_w))
    noise = np.full(len(uav), s.noise_w)
    d1 = design_phases(a, fac, noise, P2Settings(method="bcd"))
    monkeypatch.setattr(jamming_samples, "CHUNK_BUDGET_BYTES", 0)
    d2 = design_phases(a, fac, noise, P2Settings(method="bcd"))
    assert np.allclose(d1.objective_bps_hz, d2.objective_bps_hz, rtol=1e-6)
