from dataclasses import replace

import numpy as np
import pytest

from irs_lib.model.gains import factored_link_vectors, link_vectors
from irs_lib.model.jammer import design_samples
from irs_lib.solvers.phases.algorithm1 import (
    design_phases,
    sample_powers,
    weighted_jamming_matrix,
)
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
    assert np.allclose(weighted_jamming_matrix(fac, alpha), weighted_jamming_matrix(dense, alpha), rtol=1e-12, atol=1e-30)
    idx = np.array([4, 1])
    assert np.allclose(fac[idx].dense(), dense[idx])


def test_design_is_the_same_with_either_form(rng):
    s, uav, samples = _data(rng)
    a = link_vectors(s, uav, s.gn_m)
    dense = np.sqrt(s.jammer_power_w) * link_vectors(s, uav, samples)
    fac = factored_link_vectors(s, uav, samples, np.sqrt(s.jammer_power_w))
    noise = np.full(len(uav), s.noise_w)
    for method in ("bcd", "maxmin"):
        d1 = design_phases(a, dense, noise, method=method, rng=np.random.default_rng(0))
        d2 = design_phases(a, fac, noise, method=method, rng=np.random.default_rng(0))
        assert np.allclose(d1.objective_bps_hz, d2.objective_bps_hz, rtol=1e-9)
        assert np.allclose(d1.worst_sample_bps_hz, d2.worst_sample_bps_hz, rtol=1e-9)
