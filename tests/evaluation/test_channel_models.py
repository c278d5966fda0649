"""One design under both channel models: the four rates, and the flag above 5 %."""

from types import SimpleNamespace

import numpy as np

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.channel_models import (
    COMPARED_RATES,
    compare_rates,
    evaluate_channel_models,
)
from tests.conftest import IRS_G, system_for


def _ev(**rates):
    return SimpleNamespace(**{name: rates.get(name, 1.0) for name in COMPARED_RATES})


def test_flag_follows_the_relative_difference():
    rows = compare_rates({"far_field": _ev(rate_nominal_bps_hz=2.0), "exact": _ev(rate_nominal_bps_hz=2.11)})
    by = {r["rate"]: r for r in rows}
    assert [r["rate"] for r in rows] == list(COMPARED_RATES)
    assert np.isclose(by["rate_nominal_bps_hz"]["exact_relative_difference"], 0.055)
    assert by["rate_nominal_bps_hz"]["exact_differs"] and not by["rate_mc_mean_bps_hz"]["exact_differs"]
    rows = compare_rates({"far_field": _ev(rate_nominal_bps_hz=2.0), "exact": _ev(rate_nominal_bps_hz=2.09)})
    assert not rows[0]["exact_differs"]
    # a larger threshold, and a worst case that drops to zero
    assert not compare_rates({"far_field": _ev(rate_nominal_bps_hz=2.0), "exact": _ev(rate_nominal_bps_hz=2.11)},
                             threshold=0.1)[0]["exact_differs"]
    assert compare_rates({"far_field": _ev(rate_per_slot_worst_bps_hz=0.0),
                          "exact": _ev(rate_per_slot_worst_bps_hz=0.0)})[1]["exact_relative_difference"] == 0.0


def test_both_models_on_one_design():
    params, s = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_G}", "scenario.jammer_radius_m=20",
                           "scenario.irs.lx=4", "scenario.irs.lz=4")
    evs = evaluate_channel_models(baseline_solution(s), s, params.evaluation)
    assert set(evs) == {"far_field", "exact"}
    rows = compare_rates(evs)
    # the same design: equal direct paths, different reflected ones (IRS-G is 5.1 m from the GN)
    assert all(r["far_field"] != r["exact"] for r in rows)
