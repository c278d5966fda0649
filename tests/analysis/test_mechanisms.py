"""Mechanisms are computed: the quantities against their definitions, and the sentences follow the numbers."""

from dataclasses import replace

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import trajectory_stats
from irs_lib.analysis.claims_map import claims_map
from irs_lib.analysis.mechanisms import (
    above_gn_m,
    amplitude_ratio,
    deployment,
    direct_hover_optimum,
    hover_point,
    jamming_noise_crossover_dbm,
    max_share_near_gn,
    mechanism_context,
    mechanisms,
    suppression_db,
)
from irs_lib.analysis.vocabulary import HOVER_RADIUS_M, METRIC, G, M, W
from irs_lib.design.initial_trajectory import via_point
from irs_lib.model.gains import link_vectors
from tests.conftest import IRS_G, IRS_M, system_for


def test_crossover_is_where_the_direct_jamming_equals_the_noise(paper):
    _, s = paper
    q = above_gn_m(s)
    pm_w = 10 ** ((jamming_noise_crossover_dbm(s, q) - 30) / 10)
    d = np.linalg.norm(q - s.jammer_center_m)
    assert np.isclose(pm_w * s.rho / d**2, s.noise_w, rtol=1e-12)
    assert np.isclose(jamming_noise_crossover_dbm(s, q), -37.24,
                      atol=0.01)     # 122.5 m from the jammer, -109 dBm of noise


def test_direct_optimum_maximises_d_mu_over_d_gu(paper):
    _, s = paper
    # GN (200, 100), jammer (250, 50), H_u = 100: the maximiser lies 70.7 m beyond the GN on the jammer-GN line
    p, ratio = direct_hover_optimum(s)
    assert np.allclose(p, [150.0, 150.0, 100.0], atol=1.0)
    assert ratio > np.linalg.norm(above_gn_m(s) - s.jammer_center_m) / s.uav_height_m
    moved, _ = direct_hover_optimum(replace(s, jammer_center_m=np.array([150.0, 50.0, 0.0])))
    assert np.allclose(moved, [250.0, 150.0, 100.0], atol=1.0)


def test_amplitude_ratio_is_the_coherent_reflected_over_the_direct_amplitude(paper, rng):
    _, s = paper
    uav = np.column_stack([rng.uniform(0, 400, 5), rng.uniform(0, 200, 5), np.full(5, 100.0)])
    for irs in (IRS_G, IRS_M):
        sd = replace(s, irs_m=np.array(irs))
        for tx in (sd.gn_m, sd.jammer_center_m):
            w = link_vectors(sd, uav, tx)
            assert np.allclose(amplitude_ratio(sd, uav, tx), np.abs(w[:, :-1]).sum(axis=1) / np.abs(w[:, -1]),
                               rtol=1e-12)
    dep = deployment(M, replace(s, irs_m=np.array(IRS_M)))
    assert np.isclose(dep.with_elements(int(round(dep.nulling_elements))).jammer, 1.0, atol=0.01)
    assert dep.jammer_worst > dep.jammer          # the closest admissible jammer is nearer the IRS than the centre
    assert suppression_db(0.5) == 20 * np.log10(2) and suppression_db(1.0) == np.inf


def test_hover_point_and_the_hover_budget(paper, smoke):
    q = np.array([[0, 0, 100.0]] + [[100.0 + i, 50.0, 100.0] for i in range(6)] + [[300.0, 150.0, 100.0]] * 2)
    p, share = hover_point(q)
    assert np.allclose(p, [102.5, 50.0, 100.0]) and share == 6 / 8
    for _, s in (paper, smoke):
        bound = max_share_near_gn(s)
        q = via_point(s, above_gn_m(s))               # flies to the GN at full speed and stays as long as it can
        assert trajectory_stats(q, s.gn_m, s.jammer_center_m)["hover_share"] <= bound + 1e-12
    assert max_share_near_gn(smoke[1]) == 0.25 and max_share_near_gn(paper[1]) == 0.85


def _fig3(m20_low):
    pms = (-60.0, -40.0, 0.0, 40.0)
    vals = {(G, 0.0): [5, 4, 3, 2], (M, 0.0): [4.5, 3.8, 3.2, 2.6], (W, 0.0): [4, 3, 2, 1],
            (G, 20.0): [4.8, 3.5, 2.5, 1.5], (M, 20.0): [m20_low, 2.5, 1.2, 0.4], (W, 20.0): [3.8, 2.8, 1.8, 0.8]}
    rows = [{"label": lbl, "jammer_radius_m": r, "jammer_power_dbm": pm, METRIC: v, "status": "ok"}
            for (lbl, r), vs in vals.items() for pm, v in zip(pms, vs)]
    return pd.DataFrame(rows)


def _ctx(irs_m=IRS_M, lx=10, radius=20.0):
    _, s = system_for("paper.yaml", f"scenario.irs.position_m={list(irs_m)}", f"scenario.irs.lx={lx}",
                      f"scenario.jammer_radius_m={radius}")
    _, g = system_for("paper.yaml", f"scenario.irs.lx={lx}")
    return mechanism_context({G: g, M: s})


def _sentence(cmap, ctx, claim):
    m = mechanisms(cmap, ctx)
    return m[m["claim"] == claim].iloc[0]


def test_sentence_follows_the_numbers():
    cmap = claims_map(_fig3(3.9))                                # 3d fails at -60 dBm only (IRS-M above w/o IRS)
    ctx = _ctx()
    row = _sentence(cmap, ctx, "3d")
    assert row.fails_at == [-60.0]
    assert f"p_m* = {ctx.crossover_dbm:.1f} dBm" in row.explanation and "noise-limited" in row.explanation
    dep = ctx.deployments[M]
    assert f"a_m = {dep.jammer:.3g}" in row.explanation and f"L = {dep.n_elements}" in row.explanation
    # fewer elements: the ratios (and the dB figures) in the sentence change with them
    small = _ctx(lx=2)
    other = _sentence(cmap, small, "3d").explanation
    assert other != row.explanation and f"a_m = {small.deployments[M].jammer:.3g}" in other
    # the IRS moved away from the jammer: a_m drops
    far = _ctx(irs_m=(280.0, 20.0, 5.0))
    assert far.deployments[M].jammer < dep.jammer
    assert f"a_m = {far.deployments[M].jammer:.3g}" in _sentence(cmap, far, "3d").explanation
    # the jammer closer to the GN: the crossover power moves, and so does the sentence
    _, s = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}")
    near = mechanism_context({M: replace(s, jammer_center_m=np.array([210.0, 90.0, 0.0]))})
    assert near.crossover_dbm < ctx.crossover_dbm
    assert f"p_m* = {near.crossover_dbm:.1f} dBm" in _sentence(cmap, near, "3d").explanation


def test_failure_on_the_other_side_of_the_crossover_changes_the_wording():
    ctx = _ctx()
    low = _sentence(claims_map(_fig3(3.9)), ctx, "3d").explanation
    df = _fig3(3.5)
    df.loc[(df.label == M) & (df.jammer_radius_m == 20.0) & (df.jammer_power_dbm == 40.0), METRIC] = 0.9
    high = _sentence(claims_map(df), ctx, "3d")
    assert high.fails_at == [40.0]
    assert "jamming-limited" in high.explanation and "noise-limited" not in high.explanation
    assert "noise-limited" in low


def test_claims_that_hold_everywhere_are_left_out_and_hover_claims_use_the_trajectories():
    cmap = claims_map(_fig3(3.5))
    assert "3d" not in set(mechanisms(cmap, _ctx())["claim"])
    # a trajectory that never comes near the GN: 2a fails, and the hover point is in the sentence
    _, s = system_for("paper.yaml")
    q = np.array([[0, 0, 100.0]] + [[150.0, 150.0, 100.0]] * 99 + [[400.0, 200.0, 100.0]])
    traj = pd.DataFrame([{"label": G, "jammer_radius_m": 0.0, "jammer_power_dbm": 30.0, "status": "ok", METRIC: 1.0,
                          "q": q,
                          **trajectory_stats(q, s.gn_m, s.jammer_center_m)}])
    ctx = mechanism_context({W: replace(s, irs_m=None, irs_lx=0, irs_lz=0), G: s}, traj)
    row = _sentence(claims_map(trajectories=traj), ctx, "2a")
    assert "near (150, 150) m" in row.explanation and "0 m from the direct optimum" in row.explanation
    assert f"at most {100 * max_share_near_gn(s):.0f} % of the slots within {HOVER_RADIUS_M:g} m" in row.explanation
