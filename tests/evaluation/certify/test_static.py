"""The static search (irs_lib.evaluation.certify.static) reports an exhausted budget; its agreement with brute
force, under every channel model and convention, is in test_models.py."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify import CertifySettings, certify_static


def test_budget_exhaustion_is_reported(small_case):
    system, design, _, rates = small_case
    st = certify_static(system, *design, CertifySettings(tolerance_bps_hz=1e-6, max_boxes_static=300))
    assert not st.converged and st.bracket_bps_hz > 1e-6
    assert st.boxes_explored <= 300
    assert st.rate_lower_bound_bps_hz <= rates.mean(axis=0).min() + 1e-12


def test_static_seeds_must_be_positions(small_case):
    system, design, _, _ = small_case
    with pytest.raises(ConfigError, match="seed_points_m"):
        certify_static(system, *design, seed_points_m=np.zeros((2, 4, 3)))
