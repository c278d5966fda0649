"""The per-slot search (irs_lib.evaluation.certify.per_slot) does not depend on the chunk size, reports an
exhausted budget, and names a malformed argument; its agreement with brute force, under every channel model
and convention, is in test_models.py."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError, IrsLibError
from irs_lib.evaluation.certify import CertifySettings, certify_per_slot


@pytest.mark.slow
def test_results_do_not_depend_on_the_chunk_size(small_case):
    system, design, _, rates = small_case
    a = certify_per_slot(system, *design)
    b = certify_per_slot(system, *design, CertifySettings(chunk_pairs=8))
    assert b.converged
    assert np.all(np.abs(a.worst_rate_bps_hz - b.worst_rate_bps_hz) <= 1e-3)
    assert np.all(b.rate_lower_bound_bps_hz <= rates.min(axis=1) + 1e-12)


def test_budget_exhaustion_is_reported(small_case):
    system, design, _, rates = small_case
    ps = certify_per_slot(system, *design, CertifySettings(tolerance_bps_hz=1e-6, max_boxes_per_slot=300))
    assert not ps.converged and not np.all(ps.slot_converged)
    assert np.all(ps.rate_lower_bound_bps_hz <= rates.min(axis=1) + 1e-12)      # the bracket is still honest
    assert np.all(ps.bracket_bps_hz[~ps.slot_converged] > 1e-6)
    assert np.all(ps.boxes_explored <= 300)
    deep = certify_per_slot(system, *design, CertifySettings(tolerance_bps_hz=1e-6, max_depth=2))
    assert not deep.converged


@pytest.mark.parametrize("kwargs, match", [
    (dict(theta=np.zeros((3, 5))), "theta"),
    (dict(uav_m=np.zeros((3, 2))), "uav_m"),
    (dict(p_w=-np.ones(3)), "p_w"),
    (dict(g0=np.ones(4)), "g0"),
    (dict(seed_points_m=np.zeros((2, 2))), "seed_points_m"),
    (dict(uav_m=np.array([[250.0, 50.0, 0.5]] * 3)), "hemisphere"),
])
def test_bad_input_names_the_argument(kwargs, match, small_case):
    system, (uav, theta, p, g0), _, _ = small_case
    args = dict(uav_m=uav, theta=theta, p_w=p, g0=g0)
    args.update({k: v for k, v in kwargs.items() if k in args})
    extra = {k: v for k, v in kwargs.items() if k not in args}
    with pytest.raises(ConfigError, match=match) as err:
        certify_per_slot(system, args["uav_m"], args["theta"], args["p_w"], args["g0"], **extra)
    assert isinstance(err.value, IrsLibError)
