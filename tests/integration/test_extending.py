"""The worked example of docs/extending.md: a scheme registered from outside the design loop."""

import numpy as np

import examples.hover_above_gn as example
from irs_lib.config.loading import load_params
from irs_lib.core.errors import ConfigError
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.design.schemes import SCHEME_BUILDERS, register_scheme, run_scheme
from irs_lib.evaluation.check import constraint_violations
from irs_lib.model.gains import aligned_phases, link_vectors
from tests.conftest import PARAMS


def test_a_registered_scheme_runs_through_the_unchanged_design_loop():
    params = load_params(PARAMS / "smoke.yaml", [f"design.scheme={example.NAME}"])
    run = run_scheme(params)
    sol, system = run.result.solution, run.system
    q = initial_trajectory(system, "via_gn")
    assert np.array_equal(sol.q_m, q)                                              # it hovers above the GN
    assert np.allclose(sol.theta, aligned_phases(link_vectors(system, q[1:], system.gn_m)))
    assert not constraint_violations(sol, system)
    m = run.metrics()
    assert m["scheme"] == example.NAME and m["status"] == "ok"
    assert m["rate_per_slot_worst_lower_bound_bps_hz"] <= m["rate_per_slot_worst_bps_hz"] <= m["rate_nominal_bps_hz"]


def test_unknown_and_duplicate_schemes_are_refused():
    try:
        load_params(PARAMS / "smoke.yaml", ["design.scheme=no_such_scheme"])
    except ConfigError as exc:
        assert "design.scheme" in str(exc) and example.NAME in str(exc)      # the message lists the registered one
    else:
        raise AssertionError("an unknown scheme was accepted")
    try:
        register_scheme(example.NAME, SCHEME_BUILDERS[example.NAME])
    except ConfigError:
        pass
    else:
        raise AssertionError("a second registration under the same name was accepted")
