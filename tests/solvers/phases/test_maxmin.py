"""Tests of the batched max-min phase design and its SDR certificate (irs_lib.solvers.phases.maxmin).

Instances: the paper's line-of-sight geometry (tests.helpers.instances, IRS-G and IRS-M, a UPA of up to
4 x 4 elements, jammer samples uniform in the D_m = 20 m ball) and i.i.d. Rayleigh vectors; all
seeded. The reference is an independent per-slot refinement (scipy L-BFGS-B per slot, start and
sharpness: tests/solvers/phases/reference_maxmin.py). Tolerances: tests/solvers/phases/tolerances.py.
"""

import zlib

import numpy as np
import pytest

from irs_lib.config.loading import load_params, params_from_dict
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.design.ao import Designer
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.model.gains import factored_link_vectors, link_vectors, unit_modulus_vector
from irs_lib.model.jamming_samples import FactoredJamming
from irs_lib.pipeline.sweeps import sweep_points
from irs_lib.solvers.phases.algorithm1 import design_phases, maxmin_sdr_bounds_bps_hz
from irs_lib.solvers.phases.maxmin import (
    MaxminBoundOptions,
    MaxminOptions,
    design_maxmin_batched,
    maxmin_sdr_bound,
    worst_sample_sinr,
)
from irs_lib.solvers.phases.settings import P2Settings
from tests.conftest import PARAMS
from tests.helpers.instances import (
    IRS_G_M,
    IRS_M_M,
    UAV_XY_M,
    jammer_ball_samples,
    los_p2_instance,
    paper_system,
    rayleigh_p2_instance,
)
from tests.solvers.phases.reference_maxmin import reference_maxmin
from tests.solvers.phases.tolerances import (
    IPM_GAP_DB,
    IPM_REL,
    ROUNDING_BPS_HZ,
    SCS_GAP_DB,
    SCS_REL,
    sinr,
)

#: The bisection's bracket width (relative) and the dual bound's stopping gap to its model.
BOUND_REL_TOL = MaxminBoundOptions().rel_tol


def _rate(sinr_linear):
    return np.log2(1.0 + np.asarray(sinr_linear))


def los_instance(rng, lx=4, lz=4, n_samples=40, irs=IRS_M_M):
    """Noise-normalised a (5, L+1), b (5, T, L+1) in the paper's geometry, UAV at 100 m."""
    system = paper_system(lx, lz, irs)
    uav = np.column_stack([UAV_XY_M, np.full(len(UAV_XY_M), 100.0)])
    a, b, noise = los_p2_instance(system, uav, jammer_ball_samples(system, (len(uav), n_samples), rng))
    return a / np.sqrt(noise)[:, None], b / np.sqrt(noise)[:, None, None]


def rayleigh_instance(rng, n_slots, n_elements, n_samples, jam_scale=1.5):
    a, b, noise = rayleigh_p2_instance(rng, n_slots, n_elements, n_samples, amplitude=np.sqrt(2) * 1e-6,
                                       jam_scale=jam_scale, noise_w=1e-12)
    return a / np.sqrt(noise)[:, None], b / np.sqrt(noise)[:, None, None]


def algorithm1_theta(a, b):
    """Algorithm 1 with "bcd" on noise-normalised data (noise 1): the start of "maxmin"."""
    return design_phases(a, b, np.ones(len(a)), P2Settings(method="bcd", max_alpha_iterations=10)).theta


# -- quality ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("irs", [IRS_G_M, IRS_M_M], ids=["IRS-G", "IRS-M"])
def test_matches_or_beats_the_per_slot_reference_in_line_of_sight(irs):
    a, b = los_instance(np.random.default_rng(20), irs=irs)
    theta0 = algorithm1_theta(a, b)
    fast = design_maxmin_batched(a, b, theta0)                   # default: one start
    _, reference = reference_maxmin(a, b, theta0)                # five starts
    assert np.all(_rate(fast.worst_sinr) >= _rate(reference) - 1e-4)
    assert np.all(fast.worst_sinr >= fast.start_worst_sinr)


@pytest.mark.slow
def test_matches_the_per_slot_reference_on_iid_channels_with_its_starts():
    # (P2-mm) has local maxima here; with the same 4 extra starts the two methods can still end in
    # different ones (the largest loss seen in 72 slots was 1.8e-3 bit/s/Hz), so the per-slot
    # tolerance is 5e-3 and the mean must not be lower
    rng = np.random.default_rng(21)
    fast_rates, reference_rates, start_rates = [], [], []
    for n_elements, n_samples in ((4, 8), (8, 30), (16, 60)):
        a, b = rayleigh_instance(rng, 4, n_elements, n_samples)
        theta0 = algorithm1_theta(a, b)
        fast = design_maxmin_batched(a, b, theta0, MaxminOptions(n_extra_starts=4))
        _, reference = reference_maxmin(a, b, theta0)
        fast_rates.append(_rate(fast.worst_sinr))
        reference_rates.append(_rate(reference))
        start_rates.append(_rate(fast.start_worst_sinr))
    fast_rates, reference_rates, start_rates = map(np.concatenate, (fast_rates, reference_rates, start_rates))
    assert np.all(fast_rates >= reference_rates - 5e-3)
    assert fast_rates.mean() >= reference_rates.mean() - 1e-5
    assert np.mean(fast_rates - start_rates) > 0.3             # Algorithm 1 leaves a lot here


def _grid_max_min(a, b, points=512, n_best=8, zoom=16):
    """Max of the worst-sample SINR over a grid of the 2 phases, refined on finer grids (+-2 cells)
    around the n_best grid points."""
    def worst(th):
        s = unit_modulus_vector(th)
        return np.abs(s @ a) ** 2 / (np.max(np.abs(s @ b.T) ** 2, axis=1) + 1.0)

    grid = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
    theta = np.stack(np.meshgrid(grid, grid, indexing="ij"), -1).reshape(-1, 2)
    values = worst(theta)
    fine = np.linspace(-2.0, 2.0, 4 * zoom + 1) * (2 * np.pi / points)
    offsets = np.stack(np.meshgrid(fine, fine, indexing="ij"), -1).reshape(-1, 2)
    best = values.max()
    for centre in theta[np.argsort(-values)[:n_best]]:
        best = max(best, worst(centre + offsets).max())
    return best


def test_agrees_with_brute_force_for_two_elements():
    rng = np.random.default_rng(22)
    instances = [rayleigh_instance(rng, 4, 2, 6, jam_scale=0.8), los_instance(rng, 2, 1, n_samples=20)]
    for a, b in instances:
        result = design_maxmin_batched(a, b, algorithm1_theta(a, b), MaxminOptions(n_extra_starts=4))
        for n in range(len(a)):
            optimum = _grid_max_min(a[n], b[n])
            assert abs(_rate(result.worst_sinr[n]) - _rate(optimum)) <= 1e-3


def test_is_monotone_and_consistent_from_random_starts():
    rng = np.random.default_rng(23)
    for a, b in (los_instance(rng, 3, 3), rayleigh_instance(rng, 5, 6, 12)):
        theta0 = rng.uniform(0.0, 2 * np.pi, (len(a), a.shape[1] - 1))
        result = design_maxmin_batched(a, b, theta0)
        assert np.allclose(result.start_worst_sinr, worst_sample_sinr(a, b, unit_modulus_vector(theta0)), rtol=1e-12)
        assert np.all(result.worst_sinr >= result.start_worst_sinr)
        assert np.array_equal(result.improved, result.worst_sinr > result.start_worst_sinr)
        assert np.all(result.improved)                           # random phases are easy to improve
        assert np.allclose(worst_sample_sinr(a, b, result.s), result.worst_sinr, rtol=1e-12)
        assert np.allclose(np.abs(result.s), 1.0, atol=1e-12) and np.all(result.s[:, -1] == 1)
        assert np.all((result.theta >= 0) & (result.theta < 2 * np.pi))
        again = design_maxmin_batched(a, b, result.theta)        # from its own output: never lower
        assert np.all(again.worst_sinr >= result.worst_sinr * (1 - 1e-12))


def test_edge_cases_keep_the_start():
    rng = np.random.default_rng(24)
    a, b = rayleigh_instance(rng, 3, 4, 5)
    a[1] = 0.0                                                    # no signal in slot 1
    theta0 = rng.uniform(0.0, 2 * np.pi, (3, 4))
    result = design_maxmin_batched(a, b, theta0)
    assert np.allclose(result.theta[1], theta0[1]) and result.worst_sinr[1] == 0 and not result.improved[1]
    assert np.all(result.improved[[0, 2]])
    no_samples = design_maxmin_batched(a, b[:, :0], theta0)
    assert np.allclose(no_samples.theta, theta0) and not np.any(no_samples.improved)
    no_irs = design_maxmin_batched(a[:, -1:], b[:, :, -1:], np.zeros((3, 0)))
    assert no_irs.s.shape == (3, 1) and np.all(no_irs.s == 1)
    with pytest.raises(ConfigError):
        design_maxmin_batched(a, b, theta0[:, :-1])
    with pytest.raises(ConfigError):
        design_maxmin_batched(a, b[:, :, :-1], theta0)


def test_factored_and_dense_jammer_vectors_give_the_same_design():
    rng = np.random.default_rng(25)
    system = paper_system(3, 3, IRS_M_M)
    uav = np.column_stack([UAV_XY_M, np.full(len(UAV_XY_M), 100.0)])
    samples = jammer_ball_samples(system, (30,), rng)
    root = np.sqrt(system.noise_w)
    a = link_vectors(system, uav, system.gn_m) / root
    dense = link_vectors(system, uav, samples) / root
    factored = factored_link_vectors(system, uav, samples, 1.0 / root)
    assert isinstance(factored, FactoredJamming)
    theta0 = algorithm1_theta(a, dense)
    two_starts = MaxminOptions(n_extra_starts=2)
    one = design_maxmin_batched(a, dense, theta0, two_starts)
    other = design_maxmin_batched(a, factored, theta0, two_starts)
    assert np.allclose(one.worst_sinr, other.worst_sinr, rtol=1e-9)
    # chunks of slots and repeated runs give the same result
    chunked = design_maxmin_batched(a, factored, theta0, MaxminOptions(n_extra_starts=2, chunk_slots=2))
    assert np.allclose(chunked.worst_sinr, other.worst_sinr, rtol=1e-12)
    assert np.array_equal(design_maxmin_batched(a, factored, theta0, two_starts).s, other.s)


# -- the certificate -------------------------------------------------------------------------------

@pytest.mark.slow
def test_never_exceeds_the_max_min_sdr_bound():
    rng = np.random.default_rng(26)
    (a_los, b_los), (a_iid, b_iid) = los_instance(rng, 2, 2, n_samples=30), rayleigh_instance(rng, 2, 6, 20)
    for a, b in ((a_los[:2], b_los[:2]), (a_iid, b_iid)):
        result = design_maxmin_batched(a, b, algorithm1_theta(a, b), MaxminOptions(n_extra_starts=4))
        for n in range(len(a)):
            full = maxmin_sdr_bound(a[n], b[n], result.s[n], MaxminBoundOptions(n_samples=None))
            subset = maxmin_sdr_bound(a[n], b[n], result.s[n], MaxminBoundOptions(n_samples=8))
            assert full.status == "optimal" and full.samples.size == b.shape[1] and subset.samples.size == 8
            # SCS values: each within SCS_REL of its relaxation's optimum
            assert result.worst_sinr[n] <= full.value * (1 + SCS_REL)
            assert full.gap_db(result.worst_sinr[n]) >= SCS_GAP_DB
            assert subset.value >= full.value * (1 - 2 * SCS_REL)     # fewer samples: a larger relaxation
            # the bisection's bracket is BOUND_REL_TOL wide (relative), its feasibility tests by SCS
            bisection = maxmin_sdr_bound(a[n], b[n], result.s[n], MaxminBoundOptions(n_samples=8, method="bisection"))
            assert bisection.value == pytest.approx(subset.value, rel=BOUND_REL_TOL + SCS_REL)
            # any weights bound the relaxation; the dual's value is certified by the IPM
            dual = maxmin_sdr_bound(a[n], b[n], result.s[n], MaxminBoundOptions(n_samples=8, method="dual"))
            assert dual.value >= subset.value * (1 - SCS_REL - IPM_REL)


def test_the_relaxation_is_tight_in_line_of_sight():
    """The bound is at most 0.01 dB above the design, and below it by no more than its solver's
    accuracy: SCS_GAP_DB for the Charnes-Cooper SDP (SCS), IPM_GAP_DB for the dual bound (IPM)."""
    a, b = los_instance(np.random.default_rng(27), 2, 2, n_samples=30)
    result = design_maxmin_batched(a, b, algorithm1_theta(a, b))
    for n in range(2):
        exact = maxmin_sdr_bound(a[n], b[n], result.s[n])
        dual = maxmin_sdr_bound(a[n], b[n], result.s[n], MaxminBoundOptions(method="dual"))
        assert SCS_GAP_DB <= exact.gap_db(result.worst_sinr[n]) <= 0.01
        assert IPM_GAP_DB <= dual.gap_db(result.worst_sinr[n]) <= 0.01


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
def test_a_failed_sdr_solve_raises():
    a, b = los_instance(np.random.default_rng(28), 2, 2, n_samples=10)
    with pytest.raises(SolverError):
        maxmin_sdr_bound(a[0], b[0], options=MaxminBoundOptions(solver="SCS", solver_options={"max_iters": 2}))
    with pytest.raises(ConfigError, match="MaxminBoundOptions.method"):
        MaxminBoundOptions(method="nope")
    with pytest.raises(ConfigError, match="MaxminOptions.betas"):
        MaxminOptions(betas=(16.0, 4.0))
    with pytest.raises(ConfigError, match="MaxminOptions.chunk_slots"):
        MaxminOptions(chunk_slots=0)


def test_design_phases_records_the_max_min_bound():
    rng = np.random.default_rng(29)
    system = paper_system(2, 2, IRS_M_M)
    uav = np.column_stack([UAV_XY_M, np.full(len(UAV_XY_M), 100.0)])
    a, b, noise = los_p2_instance(system, uav, jammer_ball_samples(system, (20,), rng))
    design = design_phases(a, b, noise, P2Settings(method="maxmin", sdr_slots=[0, 3]))
    paper = design_phases(a, b, noise, P2Settings(method="bcd"))
    # never worse by construction; the rates are recomputed from phases that went through angle()
    assert np.all(design.worst_sample_bps_hz >= paper.worst_sample_bps_hz - ROUNDING_BPS_HZ)
    assert np.all(np.isnan(design.sdr_bound_bps_hz[[1, 2, 4]]))
    # the recorded bound (bound_method "sdr": the Charnes-Cooper SDP by SCS) and the dual one (IPM)
    recorded = sinr(design.sdr_bound_bps_hz[[0, 3]])
    assert np.all(recorded >= sinr(design.worst_sample_bps_hz[[0, 3]]) * (1 - SCS_REL))
    fast = maxmin_sdr_bounds_bps_hz(a, b, noise, design.s, [0, 3])
    assert np.all(sinr(fast) >= recorded * (1 - SCS_REL - IPM_REL))
    assert np.all(fast - design.worst_sample_bps_hz[[0, 3]] <= 1e-3)


def test_algorithm2_records_the_max_min_gap_of_its_phases():
    params = load_params(PARAMS / "smoke.yaml", ["design.p2_method=maxmin"])
    system = resolve(params)
    designer = Designer(params, system)
    q = initial_trajectory(system, params.design.initial_trajectory)
    p_w = np.full(system.n_slots, system.p_avg_w)
    theta, phase_design = designer.phases(q[1:], p_w)
    assert phase_design.method == "maxmin" and theta.shape == (system.n_slots, system.n_elements)
    gap = designer.sdr_gap_db(q[1:], p_w, phase_design)
    # the max-min SDR gap of the worst sample (dB) on the checked slots, not the eq. (12) one
    slots = np.linspace(0, system.n_slots - 1, params.design.sdr_check_slots).round().astype(int)
    a, b = designer._p2_data(q[1:], p_w)
    bound = maxmin_sdr_bounds_bps_hz(a, b, np.full(system.n_slots, system.noise_w), phase_design.s, slots)
    got = phase_design.worst_sample_bps_hz[slots]
    assert gap == pytest.approx(np.max(10 * np.log10(sinr(bound) / sinr(got))), rel=1e-9)
    assert IPM_GAP_DB <= gap <= 0.05                 # the dual bound (IPM), certified


def _ablation_systems():
    """(point id, system) of every point of the max-min ablation sweeps (params/ablation_maxmin_*.yaml):
    both deployments at D_m = 20 over the Fig. 3 p_m axis and the Fig. 4 L axis."""
    out = []
    for name in ("ablation_maxmin_pm.yaml", "ablation_maxmin_L.yaml"):
        for point in sweep_points(load_params(PARAMS / name)):
            out.append((point.point_id, resolve(params_from_dict(point.params))))
    return out


@pytest.mark.parametrize("point_id, system", _ablation_systems(), ids=lambda v: v if isinstance(v, str) else "")
def test_never_worse_than_eq12_on_the_worst_design_sample_at_the_ablation_points(point_id, system):
    """At every ablation point's geometry, p_avg and p_m, max-min phases (started from the eq. (12)
    design) reach at least the eq. (12) design's worst-sample rate in every slot."""
    rng = np.random.default_rng(zlib.crc32(point_id.encode()))
    uav = np.column_stack([UAV_XY_M, np.full(len(UAV_XY_M), system.uav_height_m)])
    a, b, noise = los_p2_instance(system, uav, jammer_ball_samples(system, (len(uav), 30), rng),
                                  p_w=system.p_avg_w, p_jam_w=system.jammer_power_w)
    eq12 = design_phases(a, b, noise, P2Settings(method="bcd", max_alpha_iterations=10))
    maxmin = design_phases(a, b, noise, P2Settings(method="maxmin", max_alpha_iterations=10))
    # never worse by construction; the rates are recomputed from phases that went through angle()
    assert np.all(maxmin.worst_sample_bps_hz >= eq12.worst_sample_bps_hz - ROUNDING_BPS_HZ)
