"""b-bit phases in Algorithm 2 and the quantised scheme (design.phase_bits, params/smoke.yaml)."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.design.ao import Designer, run_design
from irs_lib.design.schemes import run_scheme
from irs_lib.solvers.phases.discrete import quantise_phases_rad
from irs_lib.solvers.phases.unit_modulus import TWO_PI
from tests.conftest import system_for
from tests.solvers.phases.tolerances import IPM_GAP_DB

ALPHABET_ATOL_RAD = 1e-12


def off_alphabet_rad(theta, bits):
    step = TWO_PI / 2 ** bits
    r = np.mod(np.asarray(theta, dtype=float), step)
    return np.minimum(r, step - r)


def test_every_iterate_of_algorithm2_lies_on_the_alphabet():
    """Every triple Algorithm 2 forms (accepted or not) has its phases on the 2-bit alphabet, so every
    accepted iterate does; the design-side objective never decreases over the accepted iterates."""
    params, system = system_for("smoke.yaml", "design.phase_bits=2")
    designer = Designer(params, system)
    formed = []
    consistent = designer.consistent

    def recording(q_m, p_w):
        step = consistent(q_m, p_w)
        formed.append(step.solution.theta.copy())
        return step

    designer.consistent = recording
    result = run_design(params, system, designer=designer)
    assert len(formed) >= 3 and result.status == "ok"
    for theta in formed + [result.solution.theta]:
        assert off_alphabet_rad(theta, 2).max() <= ALPHABET_ATOL_RAD
    best = [row["best_objective_bps_hz"] for row in result.history]
    assert all(b1 >= b0 for b0, b1 in zip(best, best[1:]))


@pytest.mark.parametrize("bits", [1, 3])
def test_run_scheme_with_bits_gives_phases_on_the_alphabet_and_the_gap_metric(bits):
    params, _ = system_for("smoke.yaml", f"design.phase_bits={bits}")
    run = run_scheme(params)
    assert off_alphabet_rad(run.result.solution.theta, bits).max() <= ALPHABET_ATOL_RAD
    m = run.metrics()
    assert m["phase_bits"] == bits
    # the continuous relaxation bounds the discrete design: its gap is >= 0 up to the IPM's accuracy
    assert m["discrete_gap_to_continuous_db"] is not None and m["discrete_gap_to_continuous_db"] >= IPM_GAP_DB
    assert m["sdr_gap_db_max"] >= IPM_GAP_DB


def test_null_bits_are_the_continuous_design():
    """design.phase_bits absent (the profile) and given as null: the same solution arrays and metrics, and no
    discrete keys in the metrics (a continuous run's metrics.json is unchanged)."""
    absent, _ = system_for("smoke.yaml")
    given, _ = system_for("smoke.yaml", "design.phase_bits=null")
    assert absent.design.phase_bits is None and given.design.phase_bits is None
    a, b = run_scheme(absent), run_scheme(given)
    for k in ("q_m", "p_w", "theta"):
        assert np.array_equal(getattr(a.result.solution, k), getattr(b.result.solution, k))
    assert a.metrics() == b.metrics()
    assert not {"phase_bits", "discrete_gap_to_continuous_db", "continuous_design_objective_bps_hz"} & set(a.metrics())
    assert np.isnan(a.result.discrete_gap_db)


def test_quantised_is_the_continuous_design_rounded():
    """quantised: the trajectory and power of the continuous proposed design, its phases rounded to the
    alphabet (nothing re-optimised), evaluated by the same certified evaluator. What is derivable about it is
    asserted: its phases are the rounding of the continuous ones, and at the continuous design's own weights the
    discrete coordinate ascent is never below that rounding (tests/solvers/phases/test_discrete.py); how the
    two compare after Algorithm 2 (other trajectories, other power) is not derivable, so it is not asserted."""
    continuous, _ = system_for("smoke.yaml")
    quantised, _ = system_for("smoke.yaml", "design.scheme=quantised", "design.phase_bits=2")
    base, rounded = run_scheme(continuous), run_scheme(quantised)
    sol, ref = rounded.result.solution, base.result.solution
    assert np.array_equal(sol.q_m, ref.q_m) and np.array_equal(sol.p_w, ref.p_w)
    assert np.array_equal(sol.theta, quantise_phases_rad(ref.theta, 2))
    assert off_alphabet_rad(sol.theta, 2).max() <= ALPHABET_ATOL_RAD
    m = rounded.metrics()
    assert m["scheme"] == "quantised" and m["phase_bits"] == 2
    assert m["continuous_design_objective_bps_hz"] == base.metrics()["design_objective_bps_hz"]
    assert m["design_objective_bps_hz"] == rounded.result.evaluation.rate_per_slot_worst_bps_hz
    assert m["discrete_gap_to_continuous_db"] >= IPM_GAP_DB
    assert m["sdr_gap_db_max"] == base.metrics()["sdr_gap_db_max"]


@pytest.mark.parametrize("overrides, message", [
    (["design.phase_bits=0"], "design.phase_bits must be null (continuous phases) or an integer 1..8"),
    (["design.phase_bits=9"], "design.phase_bits must be null (continuous phases) or an integer 1..8"),
    (["design.phase_bits=2.5"], "design.phase_bits must be null"),
    (["design.scheme=quantised"], "design.scheme = quantised needs design.phase_bits"),
    (["design.phase_bits=2", "design.p2_method=maxmin"], "needs design.p2_method in bcd | sdr | sdr_fast"),
])
def test_schema_refuses_bad_bits(overrides, message):
    with pytest.raises(ConfigError) as exc:
        system_for("smoke.yaml", *overrides)
    assert message in str(exc.value)
