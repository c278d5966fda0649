"""The certified evaluator's settings (irs_lib.evaluation.certify.settings): built from params.evaluation, and
every bad value names its field."""

from __future__ import annotations

import pytest

from irs_lib.core.errors import ConfigError, IrsLibError
from irs_lib.evaluation.certify import CertifySettings
from tests.conftest import system_for


def test_settings_from_the_parameter_file():
    params, _ = system_for("smoke.yaml", "evaluation.certify_tolerance_bps_hz=2e-3",
                           "evaluation.certify_max_boxes_per_slot=1234", "evaluation.certify_max_boxes_static=5678")
    s = CertifySettings.from_params(params.evaluation)
    assert (s.tolerance_bps_hz, s.max_boxes_per_slot, s.max_boxes_static) == (2e-3, 1234, 5678)
    assert s.max_depth == CertifySettings().max_depth and s.chunk_pairs is None
    assert CertifySettings.from_params(params.evaluation, 1e-5).tolerance_bps_hz == 1e-5


def test_chunk_size():
    assert CertifySettings(chunk_pairs=100).chunk_for(4) == 100
    assert CertifySettings().chunk_for(100) == 2**21 // 100
    assert CertifySettings().chunk_for(10**6) == 64           # never below 64 pairs
    assert CertifySettings().chunk_for(0) == 2**21             # no IRS


@pytest.mark.parametrize("kwargs, match", [
    (dict(tolerance_bps_hz=0.0), "tolerance_bps_hz"),
    (dict(tolerance_bps_hz=float("nan")), "tolerance_bps_hz"),
    (dict(max_boxes_per_slot=0), "max_boxes_per_slot"),
    (dict(max_boxes_static=2.5), "max_boxes_static"),
    (dict(max_depth=0), "max_depth"),
    (dict(chunk_pairs=3), "chunk_pairs"),
    (dict(seed_samples=0), "seed_samples"),
    (dict(seed=-1), "seed"),
])
def test_bad_settings_name_the_field(kwargs, match):
    with pytest.raises(ConfigError, match=match) as err:
        CertifySettings(**kwargs)
    assert isinstance(err.value, IrsLibError)
