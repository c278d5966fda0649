"""Several jammers through the schemes: K = 1 by scenario.jammers is byte-identical to the single-jammer keys on the
smoke profile, and K = 2 runs every scheme with the summed interference (certified per slot)."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.design.ao import Designer
from irs_lib.design.schemes import run_scheme
from irs_lib.model.gains import channel_gain
from irs_lib.model.jamming_samples import FactoredJamming
from irs_lib.solvers.phases.algorithm1 import jamming_weights, worst_sample_power
from tests.conftest import PARAMS

FIRST = "{center_m: [250.0, 50.0, 0.0], radius_m: 20.0, power_dbm: 30.0}"
SECOND = "{center_m: [120.0, 160.0, 0.0], radius_m: 15.0, power_dbm: 27.0}"
FAST = ["evaluation.certify_max_boxes_static=20000", "design.max_ao_iterations=2"]


def test_one_jammer_by_the_list_is_byte_identical_on_the_smoke_profile():
    base = run_scheme(load_params(PARAMS / "smoke.yaml"))
    listed = run_scheme(load_params(PARAMS / "smoke.yaml", [f"scenario.jammers=[{FIRST}]"]))
    a, b = base.result.solution, listed.result.solution
    for name in ("q_m", "p_w", "theta"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert base.metrics() == listed.metrics()
    assert "n_jammers" not in base.metrics()


def two_jammer_params(*extra):
    return load_params(PARAMS / "smoke.yaml", [f"scenario.jammers=[{FIRST}, {SECOND}]", *FAST, *extra])


def test_p2_data_hold_each_jammers_samples_at_its_power():
    params = two_jammer_params()
    from irs_lib.config.resolve import resolve
    system = resolve(params)
    designer = Designer(params, system)
    assert len(designer.sample_groups) == 2
    uav = np.column_stack([np.linspace(0, 400, system.n_slots), np.linspace(0, 200, system.n_slots),
                           np.full(system.n_slots, 100.0)])
    theta = np.random.default_rng(1).uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))
    a, b = designer._p2_data(uav, np.full(system.n_slots, system.p_avg_w))
    assert isinstance(b, FactoredJamming) and b.groups == tuple(len(g) for g in designer.sample_groups)
    s = np.concatenate([np.exp(1j * theta), np.ones((system.n_slots, 1))], axis=1)
    powers = b.powers(s)
    for k, (sl, g, p_k) in enumerate(zip((slice(0, b.groups[0]), slice(b.groups[0], None)), designer.sample_groups,
                                         system.jammer_powers_w)):
        assert np.allclose(powers[:, sl], p_k * channel_gain(system, uav, theta, g), rtol=1e-10)
    alpha = jamming_weights(b, s)
    assert np.allclose(alpha[:, :b.groups[0]].sum(axis=1), 1.0) and np.allclose(alpha[:, b.groups[0]:].sum(axis=1), 1.0)
    worst = worst_sample_power(b, powers)
    assert np.allclose(worst, powers[:, :b.groups[0]].max(axis=1) + powers[:, b.groups[0]:].max(axis=1))
    # P1's jamming: the effective gain at jammer 0's power
    eff = designer.worst_sample_jamming_gain(uav, theta)
    assert np.allclose(system.jammer_power_w * eff, worst, rtol=1e-10)


@pytest.mark.parametrize("scheme", ["proposed", "non_robust", "straight_line"])
def test_two_jammers_run_every_scheme(scheme):
    run = run_scheme(two_jammer_params(f"design.scheme={scheme}"))
    m = run.metrics()
    assert m["status"] == "ok" and m["n_jammers"] == 2 and len(m["static_worst_jammers_m"]) == 2
    ev = run.evaluation
    assert ev.per_slot_bracket_width_bps_hz <= m["certify_tolerance_bps_hz"] + 1e-12
    assert m["rate_per_slot_worst_lower_bound_bps_hz"] <= m["rate_per_slot_worst_bps_hz"]
    assert m["rate_per_slot_worst_bps_hz"] <= m["rate_static_worst_bps_hz"]
    assert m["rate_static_worst_lower_bound_bps_hz"] <= m["rate_static_worst_bps_hz"]
    assert m["rate_per_slot_worst_bps_hz"] <= m["rate_nominal_bps_hz"]
    # the second jammer costs rate: the same design against jammer 0 alone is better
    from irs_lib.evaluation.evaluate import evaluate
    alone = evaluate(run.result.solution, run.system.jammer_views()[0], run.params.evaluation)
    assert alone.rate_per_slot_worst_bps_hz > m["rate_per_slot_worst_bps_hz"]
