"""Algorithm 2 on the exact channel: P1 and P2 take the exact link vectors and jamming samples, and the
design warm-started from the far-field design is never below it on the exact evaluator."""

import numpy as np
import pytest

from irs_lib.design.ao import Designer
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.channels import los_channel
from irs_lib.model.exact import exact_irs_channel
from irs_lib.model.gains import cascade_factor
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_G, IRS_M, system_for


def _exact_link_vectors(system, uav, tx):
    """[c(h_xr,l) h_ru,l, h_xu] from the element channels directly: uav (N, 3), tx (M, 3) -> (N, M, L+1)."""
    refl = cascade_factor(system, exact_irs_channel(tx, system))[None] * exact_irs_channel(uav, system)[:, None]
    direct = los_channel(tx[None], uav[:, None], system.rho, system.wavelength_m)
    return np.concatenate([refl, direct[..., None]], axis=-1)


@pytest.mark.parametrize("convention", ["paper", "physical"])
def test_p1_and_p2_take_the_exact_link_vectors(convention):
    params, system = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.channel_model=exact",
                                "scenario.irs.lx=3", "scenario.irs.lz=3", f"scenario.cascade_convention={convention}")
    designer = Designer(params, system)
    assert np.all(JammerRegion.from_system(system).admissible(designer.samples_m))
    rng = np.random.default_rng(0)
    uav = np.column_stack([rng.uniform(0, 400, system.n_slots), rng.uniform(0, 200, system.n_slots),
                           np.full(system.n_slots, 100.0)])
    p = rng.uniform(0.5, 1.5, system.n_slots)
    theta = rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))
    a, b = designer._p2_data(uav, p)
    assert np.allclose(a, np.sqrt(p)[:, None] * _exact_link_vectors(system, uav, system.gn_m[None])[:, 0],
                       rtol=1e-12, atol=0)
    w = _exact_link_vectors(system, uav, designer.samples_m)
    assert np.allclose(b.dense(), np.sqrt(system.jammer_power_w) * w, rtol=1e-12, atol=0)
    s = np.concatenate([np.exp(1j * theta), np.ones((system.n_slots, 1))], axis=1)
    worst = np.max(np.abs(np.einsum("ntl,nl->nt", w, s)) ** 2, axis=1)
    assert np.allclose(designer.worst_sample_jamming_gain(uav, theta), worst, rtol=1e-12, atol=0)
    # the far-field Designer of the same problem sees other vectors (the jammer 5.1 m from IRS-M)
    far = Designer(params, with_channel_model(system, "far_field"))
    assert not np.allclose(far._p2_data(uav, p)[1].dense()[:, :, :-1], b.dense()[:, :, :-1], rtol=1e-2)


@pytest.mark.parametrize("irs, radius", [(IRS_G, 0.0), (IRS_G, 20.0), (IRS_M, 0.0), (IRS_M, 20.0)])
def test_the_warm_started_exact_design_is_never_below_the_far_field_design(irs, radius):
    """The smoke points of Fig. 2: the far-field design is the plain far-field run's; on the exact channel the
    warm-started run starts no lower than it on the design-side objective and never goes down; on the exact
    certified evaluator (which selects nothing) it is not certified below the far-field design: its per-slot
    worst rate (attained) is at least the far-field design's certified lower bound."""
    base = [f"scenario.irs.position_m={irs}", f"scenario.jammer_radius_m={radius}"]
    far_params, _ = system_for("smoke.yaml", *base)
    params, system = system_for("smoke.yaml", *base, "scenario.channel_model=exact", "design.warm_start=far_field")
    run = run_scheme(params)
    warm = run.warm_start
    plain = run_scheme(far_params)
    for k in ("q_m", "p_w", "theta"):
        assert np.array_equal(getattr(warm.far_field.solution, k), getattr(plain.result.solution, k))
    ff_exact = evaluate(plain.result.solution, system, params.evaluation)
    assert ff_exact.rate_per_slot_worst_bps_hz == warm.far_field_evaluation.rate_per_slot_worst_bps_hz
    history = run.result.history
    start_objective = Designer(params, system).evaluate(plain.result.solution).rate_per_slot_worst_bps_hz
    assert history[0]["objective_bps_hz"] >= start_objective
    assert history[0]["note"] in ("warm start kept", "warm start re-optimised")
    best = [row["best_objective_bps_hz"] for row in history]
    assert np.all(np.diff(best) >= 0)
    m = run.metrics()
    assert m["rate_per_slot_worst_bps_hz"] >= m["warm_start"]["far_field_design_rate_per_slot_worst_lower_bound_bps_hz"]
    ws = m["warm_start"]          # the far-field start's certificate on the exact channel, both brackets
    assert ws["far_field_design_rate_static_worst_lower_bound_bps_hz"] == \
        warm.far_field_evaluation.rate_static_worst_lower_bound_bps_hz
    assert (ws["far_field_design_rate_static_worst_lower_bound_bps_hz"]
            <= ws["far_field_design_rate_static_worst_bps_hz"])
    assert "kept" not in m["warm_start"]
    assert m["rate_per_slot_worst_bps_hz"] == run.evaluation.rate_per_slot_worst_bps_hz
    assert np.all(JammerRegion.from_system(system).admissible(run.evaluation.slot_worst_jammer_m))


@pytest.mark.parametrize("kept", [True, False])
def test_a_run_that_ends_on_its_warm_start_is_certified_once(monkeypatch, kept):
    """When the exact run ends on the far-field design itself (the warm start kept, nothing accepted after),
    that one solution is certified once and its certificate serves both; otherwise both are certified."""
    from dataclasses import replace

    from irs_lib.design import schemes

    params, _ = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_G}", "scenario.jammer_radius_m=20",
                           "scenario.channel_model=exact", "design.warm_start=far_field", "design.max_ao_iterations=1")
    real_run, real_evaluate, certified = schemes.run_design, schemes.evaluate, []

    def run_design(*args, start=None, **kwargs):
        result = real_run(*args, start=start, **kwargs)
        return replace(result, solution=start) if kept and start is not None else result

    def counted(solution, *args, **kwargs):
        certified.append(solution)
        return real_evaluate(solution, *args, **kwargs)

    monkeypatch.setattr(schemes, "run_design", run_design)
    monkeypatch.setattr(schemes, "evaluate", counted)
    run = run_scheme(params)
    assert run.result.solution.same_as(run.warm_start.far_field.solution) is kept
    assert len(certified) == (1 if kept else 2)
    assert (run.warm_start.far_field_evaluation is run.evaluation) is kept
    alone = real_evaluate(run.warm_start.far_field.solution, run.system, params.evaluation)
    assert alone.metrics() == run.warm_start.far_field_evaluation.metrics()
