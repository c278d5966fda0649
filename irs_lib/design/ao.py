"""Algorithm 2: alternating optimisation of power (P1), phases (P2, Algorithm 1) and trajectory (P3).

Each iteration solves P3 (SCA with the S-procedure) for the current power and phases, then makes the
new trajectory's triple consistent (phases re-optimised by P2 and power by P1 for the new positions:
phases designed for the old positions do not fit new ones, docs/algorithm2.md) and evaluates it with
the honest evaluator. The objective is the evaluator's per-slot worst-case rate (the robust criterion
of P1: "the jammer located closest to the UAV"); with D_m = 0 it is the rate. A step that lowers it is
rejected and halves the P3 trust region; the run stops when an accepted step moves the objective by
<= mu2, when the trust region falls below its minimum, or at the iteration cap.

Stopping rules: an accepted step that moves the objective by <= mu2; the trust region below its
minimum; without a trust region, or with a fixed trajectory, the first rejected step; the iteration cap.

A sub-problem that fails (an exception, a non-optimal status, non-finite output) never ends the run:
the last accepted iterate is kept, the event is recorded in the history and in ``events``, and the
result's status becomes ``degraded``. A failure of P1/P2 at the start falls back to p = p_avg and
aligned phases; only the evaluation of the start itself has nothing to fall back to and raises.
With b-bit phases (``design.phase_bits``) P2 returns phases on the alphabet {2 pi k / 2^b} (fixed phases
and the fallback's aligned phases are rounded to it), so every accepted iterate's phases lie on it and the
acceptance rule is unchanged. A Designer with ``round_final_bits`` (the ``quantised`` scheme) designs with
continuous phases and rounds the accepted design's phases once, after the loop, without re-optimising.
Details: docs/algorithm2.md, docs/p2_phases.md ("Discrete phases").
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from tqdm.auto import tqdm

from irs_lib.config.schema import Params
from irs_lib.design.baseline import baseline_solution
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.design.settings import p2_settings
from irs_lib.evaluation.evaluate import Evaluation, sampled_evaluation
from irs_lib.model.gains import (
    channel_gain,
    factored_link_vectors,
    link_vectors,
    signal_gain,
)
from irs_lib.model.jammer import design_sample_groups, design_samples
from irs_lib.model.jamming_samples import union_of_jammers
from irs_lib.model.rate import sinr_gap_db, sinr_per_w
from irs_lib.model.solution import Solution
from irs_lib.model.system import System
from irs_lib.solvers.phases.algorithm1 import (
    PhaseDesign,
    design_phases,
    maxmin_sdr_bounds_bps_hz,
    rounded_phase_design,
    sdr_bounds_bps_hz,
)
from irs_lib.solvers.phases.discrete import quantise_phases_rad
from irs_lib.solvers.power import water_filling
from irs_lib.solvers.trajectory.frozen import frozen_coefficients
from irs_lib.solvers.trajectory.sca import solve_p3

OBJECTIVE = "rate_per_slot_worst_bps_hz"

IterationHook = Callable[[int, dict, np.ndarray, np.ndarray | None], None]
"""``on_iteration(iteration, row, q_m, candidate_m)``, called by :func:`run_design` as each iteration finishes
(0 = the start): its history row (the dict of DesignResult.history, complete), the accepted (N+1, 3)
trajectory after it (m) and the trajectory P3 proposed in it (None where P3 failed; the start's own at 0).
For watching a run (a live recording); it must not modify its arguments, and it changes no number."""


@dataclass
class DesignResult:
    """What one design run produced.

    solution: the accepted consistent triple; evaluation: its evaluator output (on the design's own
    system, i.e. D_m = 0 for the non-robust scheme); history: one dict per iteration (0 = start);
    trajectories: the accepted (N+1, 3) trajectory after each iteration (index = iteration);
    candidate_trajectories: the trajectory each P3 step proposed (None where it failed);
    events: failures recorded; status: "ok" or "degraded"; sdr_gap_db: the final phases' largest gap to the
    SDR bound on the checked slots (dB of SINR; NaN where none was computed; with b-bit phases the gap of
    the continuous design that preceded the discrete step); discrete_gap_db: with b-bit phases (or rounded
    ones), the final discrete phases' largest gap to that bound (the continuous relaxation; NaN for
    continuous phases or no checked slot); time_sdr_check_s: the wall time of that check (O(L^3) per
    interior-point iteration and checked slot; measured times in docs/algorithm2.md, "Measured costs").
    """

    solution: Solution
    evaluation: Evaluation
    history: list[dict]
    trajectories: list[np.ndarray]
    candidate_trajectories: list[np.ndarray | None]
    events: list[str] = field(default_factory=list)
    sdr_gap_db: float = float("nan")
    time_sdr_check_s: float = 0.0
    discrete_gap_db: float = float("nan")

    @property
    def status(self) -> str:
        return "degraded" if self.events else "ok"


@dataclass(frozen=True)
class ConsistentStep:
    """Phases, then power, optimised for one trajectory (the paper's P2 and P1 at this Q), by
    :meth:`Designer.consistent`.

    solution: the triple (q_m (N+1, 3) m, p_w (N,) W, theta (N, L) rad); phase_design: P2's
    PhaseDesign (None without an IRS or with fixed phases); time_p2_s, time_p1_s: wall times of P2
    and P1 (s).
    """

    solution: Solution
    phase_design: PhaseDesign | None
    time_p2_s: float
    time_p1_s: float


class StepFailed(Exception):
    """A sub-problem produced no usable output (wraps the reason)."""


def _finite(name: str, arr: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(arr)):
        raise StepFailed(f"{name}: non-finite output")
    return arr


class Designer:
    """Holds the fixed data of one design run: system, parameters, jammer samples, P2 settings, P3 cache."""

    def __init__(self, params: Params, system: System, *, p2_method: str | None = None,
                 fixed_theta: np.ndarray | None = None, fixed_trajectory: np.ndarray | None = None, faults=None,
                 round_final_bits: int | None = None):
        self.params = params
        self.system = system
        design_params = params.design
        self.p2_settings = p2_settings(design_params, method=p2_method)
        self.samples_m = design_samples(system, design_params.jammer_samples, design_params.seed)   # (T, 3)
        # several jammers: each jammer's own samples (jammer 0's are samples_m), P1/P2/P3 sum over jammers
        self.sample_groups = (design_sample_groups(system, design_params.jammer_samples, design_params.seed)
                              if system.n_jammers > 1 else [self.samples_m])
        self.fixed_theta = None if fixed_theta is None else self.on_alphabet(fixed_theta)
        self.round_final_bits = round_final_bits         # the quantised scheme: round the final phases to b bits
        self.fixed_trajectory = fixed_trajectory
        self.faults = faults                             # test hook: callable(step) -> None or raises
        self.rng = np.random.default_rng([design_params.seed, 2])
        self._p3 = None
        self._outer_cache: list = []                     # the samples' outer-product table of P2, shared by every call

    # -- sub-problems ---------------------------------------------------------------------------
    def on_alphabet(self, theta: np.ndarray) -> np.ndarray:
        """theta (N, L) radians rounded to the b-bit alphabet of ``design.phase_bits``; unchanged when null."""
        bits = self.p2_settings.phase_bits
        return theta if bits is None else quantise_phases_rad(theta, bits)

    def _fault(self, step: str):
        if self.faults is not None:
            self.faults(step)

    def worst_sample_jamming_gain(self, uav_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """max_t g_m[n](sample t): the jamming P1 designs against ("closest jammer"), (N,). Several jammers: the
        effective gain at jammer 0's power, sum_k (p_k / p_0) max_{t in k} g[n](t), so that p_0 times it is the
        summed worst sampled interference."""
        if self.system.n_jammers == 1:
            return channel_gain(self.system, uav_m, theta, self.samples_m).max(axis=1)
        rel = self.system.jammer_powers_w / self.system.jammer_power_w
        return np.sum([r * channel_gain(self.system, uav_m, theta, g).max(axis=1)
                       for r, g in zip(rel, self.sample_groups)], axis=0)

    def power(self, uav_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """P1: capped water-filling on the worst sampled jamming of each slot."""
        self._fault("P1")
        system = self.system
        gain = sinr_per_w(signal_gain(system, uav_m, theta), self.worst_sample_jamming_gain(uav_m, theta),
                          system.jammer_power_w, system.noise_w)
        return _finite("P1", water_filling(gain, system.p_avg_w, system.p_max_w))

    def phases(self, uav_m: np.ndarray, p_w: np.ndarray):
        """P2 (Algorithm 1) for every slot at once; returns (theta (N, L), PhaseDesign or None)."""
        system = self.system
        if system.n_elements == 0:
            return np.zeros((system.n_slots, 0)), None
        if self.fixed_theta is not None:
            return self.fixed_theta, None
        self._fault("P2")

        a, b = self._p2_data(uav_m, p_w)
        phase_design = design_phases(a, b, np.full(system.n_slots, system.noise_w), self.p2_settings, rng=self.rng)
        return _finite("P2", np.asarray(phase_design.theta, dtype=float)), phase_design

    def _p2_data(self, uav_m: np.ndarray, p_w: np.ndarray):
        """a (N, L+1) and the factored b (N, T, L+1) of P2 for trajectory uav_m and power p_w."""
        system = self.system
        a = np.sqrt(p_w)[:, None] * link_vectors(system, uav_m, system.gn_m)
        if system.n_jammers == 1:
            b = factored_link_vectors(system, uav_m, self.samples_m, np.sqrt(system.jammer_power_w),
                                      outer_cache=self._outer_cache)
            return a, b
        # several jammers: the union of their samples, each scaled by its own power (groups: eq. 12 per jammer)
        parts = [factored_link_vectors(system, uav_m, g, np.sqrt(system.jammer_power_w)) for g in self.sample_groups]
        rel = np.sqrt(system.jammer_powers_w / system.jammer_power_w)
        return a, union_of_jammers(parts, rel, outer_cache=self._outer_cache)

    def sdr_gap_db(self, uav_m: np.ndarray, p2_power_w: np.ndarray, phase_design: PhaseDesign | None,
                   *, with_discrete: bool = False):
        """Largest gap (dB of SINR) between a phase design and the SDR bound (P2.5, by sdr_fast) on
        ``design.sdr_check_slots`` evenly spread slots; NaN when none are checked or without IRS.
        For the P2 method "maxmin": the gap of the worst-sample SINR to the max-min SDR bound.
        A discrete design (``phase_design.phase_bits`` set) is measured by its continuous objective here.

        with_discrete: return (that gap, the discrete phases' gap to the same bound), the second NaN for
        continuous phases: the bound of the continuous relaxation bounds the discrete design too (its
        alphabet lies on the unit circle), so both come from one set of SDR solves."""

        k = min(self.params.design.sdr_check_slots, self.system.n_slots)
        if phase_design is None or k == 0:
            return (float("nan"), float("nan")) if with_discrete else float("nan")
        slots = np.linspace(0, self.system.n_slots - 1, k).round().astype(int)
        a, b = self._p2_data(uav_m, p2_power_w)
        noise = np.full(self.system.n_slots, self.system.noise_w)
        if self.p2_settings.method == "maxmin":
            bound = maxmin_sdr_bounds_bps_hz(a, b, noise, phase_design.s, slots)
            got = np.asarray(phase_design.worst_sample_bps_hz)[slots]
        else:
            bound = sdr_bounds_bps_hz(a, b, noise, phase_design.alpha, slots)
            got = np.asarray(phase_design.objective_bps_hz)[slots]
        discrete_gap = float("nan")
        if phase_design.phase_bits is not None:
            discrete_gap = float(np.max(sinr_gap_db(bound, got)))
            got = np.asarray(phase_design.continuous_objective_bps_hz)[slots]
        gap = float(np.max(sinr_gap_db(bound, got)))
        return (gap, discrete_gap) if with_discrete else gap

    def rounded(self, sol: Solution, p2_power_w: np.ndarray, phase_design: PhaseDesign | None):
        """The quantised scheme's last step: sol's phases rounded to ``round_final_bits`` bits (power and
        trajectory kept, nothing re-optimised), with its design-side evaluation and its phase design (the same
        weights, for the SDR check; None where sol has none). Returns (solution, evaluation, phase design)."""
        bits = self.round_final_bits
        theta = quantise_phases_rad(sol.theta, bits)
        new = Solution(q_m=sol.q_m, p_w=sol.p_w, theta=theta)
        if phase_design is not None:
            a, b = self._p2_data(sol.q_m[1:], p2_power_w)
            phase_design = rounded_phase_design(a, b, np.full(self.system.n_slots, self.system.noise_w),
                                                phase_design, bits)
        return new, self.evaluate(new), phase_design

    def trajectory(self, q_m: np.ndarray, p_w: np.ndarray, theta: np.ndarray, trust_region_m: float | None):
        """P3: SCA on the frozen-phase model around q_m; returns the P3 result."""
        self._fault("P3")

        samples = self.samples_m if self.system.n_jammers == 1 else self.sample_groups
        model = frozen_coefficients(self.system, q_m, theta, samples)
        p3_result = solve_p3(self.system, q_m, p_w, model, trust_region_m=trust_region_m,
                             max_sca_iterations=self.params.design.max_sca_iterations)
        _finite("P3", p3_result.q)
        return p3_result

    def consistent(self, q_m: np.ndarray, p_w: np.ndarray) -> ConsistentStep:
        """Phases, then power, optimised for trajectory q_m (the paper's P2 and P1 at this Q)."""
        uav = q_m[1:]
        t0 = time.perf_counter()
        theta, phase_design = self.phases(uav, p_w)
        _finite("P2", np.asarray(theta))
        t1 = time.perf_counter()
        p_new = _finite("P1", np.asarray(self.power(uav, theta)))
        t2 = time.perf_counter()
        solution = Solution(q_m=np.array(q_m, dtype=float), p_w=p_new, theta=np.ascontiguousarray(theta, dtype=float))
        return ConsistentStep(solution, phase_design, time_p2_s=t1 - t0, time_p1_s=t2 - t1)

    def evaluate(self, sol: Solution) -> Evaluation:
        """The design-side evaluation of a triple (the sampled search, seeded by design.acceptance_seed)."""
        self._fault("evaluate")
        evaluation = sampled_evaluation(sol, self.system, self.params.evaluation, self.params.design.acceptance_seed)
        if not np.isfinite(getattr(evaluation, OBJECTIVE)):
            raise StepFailed("evaluation: non-finite objective")
        return evaluation


def _phase_summary(phase_design: PhaseDesign | None) -> dict:
    if phase_design is None:
        return {"p2_objective_bps_hz": float("nan"), "p2_worst_sample_bps_hz": float("nan"), "p2_alpha_iterations": 0}
    return {
        "p2_objective_bps_hz": float(np.mean(phase_design.objective_bps_hz)),
        "p2_worst_sample_bps_hz": float(np.mean(phase_design.worst_sample_bps_hz)),
        "p2_alpha_iterations": int(np.max(phase_design.alpha_iterations)),
    }


def run_design(params: Params, system: System, *, designer: Designer | None = None,
               progress: bool = False, on_iteration: IterationHook | None = None,
               start: Solution | None = None) -> DesignResult:
    """Algorithm 2 from Q^(0); see the module docstring. ``system`` is the system designed for;
    ``on_iteration`` (:data:`IterationHook`) is called as each iteration finishes.

    start: a warm start (e.g. the far-field design of the same scheme, ``design.warm_start``): Q^(0) is
    its trajectory, and iteration 0 keeps whichever of it and its P2/P1 re-optimisation on this system
    scores higher on the design-side objective, so the run never ends below the warm start there (every
    later step is accepted only if it raises that objective)."""
    design_params = params.design
    designer = designer or Designer(params, system)
    events: list[str] = []
    if start is not None:
        start = start.validate(system)
        q0 = np.array(start.q_m, dtype=float)
    elif designer.fixed_trajectory is not None:
        q0 = np.array(designer.fixed_trajectory, dtype=float)
    else:
        q0 = initial_trajectory(system, design_params.initial_trajectory)
    # start: p = p_avg (a warm start's own power), then P2 and P1 at Q^(0) (Algorithm 2, lines 3-6)
    p_start = np.full(system.n_slots, system.p_avg_w) if start is None else np.array(start.p_w, dtype=float)
    try:
        first = designer.consistent(q0, p_start)
        # one more pass so that P2 sees the water-filled power (Algorithm 2 alternates P1 and P2)
        p2_power = first.solution.p_w
        second = designer.consistent(q0, p2_power)
        first_step = replace(second, time_p2_s=first.time_p2_s + second.time_p2_s,
                             time_p1_s=first.time_p1_s + second.time_p1_s)
    except Exception as exc:  # noqa: BLE001 - any failure at the start falls back to the closed forms
        events.append(f"iteration 0: {type(exc).__name__}: {exc}; start kept with p = p_avg and aligned phases")

        base = baseline_solution(system)
        theta = designer.on_alphabet(base.theta) if designer.fixed_theta is None else designer.fixed_theta
        first_step, p2_power = ConsistentStep(Solution(q0, p_start, theta), None, 0.0, 0.0), p_start
    sol, phase_design = first_step.solution, first_step.phase_design
    t0 = time.perf_counter()
    evaluation = designer.evaluate(sol)
    note = ""
    if start is not None:                # the warm start as given, against its re-optimisation at Q^(0)
        warm = designer.evaluate(start)
        kept = getattr(warm, OBJECTIVE) >= getattr(evaluation, OBJECTIVE)
        if kept:
            sol, evaluation, phase_design, p2_power = start, warm, None, start.p_w
            first_step = ConsistentStep(start, None, first_step.time_p2_s, first_step.time_p1_s)
        note = "warm start kept" if kept else "warm start re-optimised"
    t_eval = time.perf_counter() - t0
    best = getattr(evaluation, OBJECTIVE)
    trust = design_params.trust_region_m
    history = [_history_row(first_step, _IterationRecord(0, True, evaluation, None, trust, 0.0, t_eval, "start",
                                                         note))]
    history[0]["best_objective_bps_hz"] = best
    trajectories = [sol.q_m.copy()]
    candidates: list[np.ndarray | None] = [sol.q_m.copy()]
    if on_iteration is not None:
        on_iteration(0, history[0], trajectories[0], candidates[0])
    optimise_q = designer.fixed_trajectory is None
    iterator = range(1, design_params.max_ao_iterations + 1)
    if progress:

        iterator = tqdm(iterator, desc=f"Algorithm 2 ({params.design.scheme})", leave=False)
    for iteration in iterator:
        note, p3_status, surrogate = "", "", None
        t_p3 = t_eval = 0.0
        if optimise_q:
            t0 = time.perf_counter()
            try:
                p3_result = designer.trajectory(sol.q_m, sol.p_w, sol.theta, trust)
                q_new, p3_status = p3_result.q, p3_result.status
                surrogate = p3_result.surrogate_bps_hz[-1] if len(p3_result.surrogate_bps_hz) else None
            except Exception as exc:  # noqa: BLE001
                q_new, p3_status = None, f"failed: {type(exc).__name__}"
                events.append(f"iteration {iteration}: P3 {type(exc).__name__}: {exc}; previous iterate kept")
            t_p3 = time.perf_counter() - t0
        else:
            q_new = sol.q_m
        candidates.append(None if q_new is None else np.array(q_new))
        accepted, ev_new, step = False, None, None
        if q_new is not None:
            try:
                cand_p2_power = sol.p_w
                step = designer.consistent(q_new, cand_p2_power)
                t0 = time.perf_counter()
                ev_new = designer.evaluate(step.solution)
                t_eval = time.perf_counter() - t0
                accepted = getattr(ev_new, OBJECTIVE) > best
            except Exception as exc:  # noqa: BLE001
                events.append(f"iteration {iteration}: {type(exc).__name__}: {exc}; previous iterate kept")
                note = "sub-problem failed"
        change = float("nan")
        if accepted:
            change = getattr(ev_new, OBJECTIVE) - best
            best, sol, evaluation = getattr(ev_new, OBJECTIVE), step.solution, ev_new
            phase_design, p2_power = step.phase_design, cand_p2_power
            note = note or "accepted"
        else:
            note = note or ("rejected: P3 failed" if q_new is None else "rejected: objective did not increase")
            if trust is not None:
                trust = trust / 2.0
        record = _IterationRecord(iteration, accepted, ev_new if ev_new is not None else evaluation, surrogate, trust,
                                  t_p3, t_eval, p3_status, note)
        history.append(_history_row(step, record))
        history[-1]["objective_change_bps_hz"] = change
        history[-1]["best_objective_bps_hz"] = best
        trajectories.append(sol.q_m.copy())
        if on_iteration is not None:
            on_iteration(iteration, history[-1], trajectories[-1], candidates[-1])
        if accepted and abs(change) <= design_params.mu2:
            break
        if not optimise_q and accepted is False:
            break
        if trust is not None and trust < design_params.min_trust_region_m:
            break
        if trust is None and not accepted:
            break
    if designer.round_final_bits is not None and system.n_elements > 0:    # quantised: round, no re-optimisation
        sol, evaluation, phase_design = designer.rounded(sol, p2_power, phase_design)
    t0 = time.perf_counter()
    try:
        final_gap, discrete_gap = designer.sdr_gap_db(sol.q_m[1:], p2_power, phase_design, with_discrete=True)
    except Exception as exc:  # noqa: BLE001 - a failed certificate does not invalidate the design
        events.append(f"SDR check: {type(exc).__name__}: {exc}")
        final_gap = discrete_gap = float("nan")
    return DesignResult(solution=sol, evaluation=evaluation, history=history, trajectories=trajectories,
                        candidate_trajectories=candidates, events=events, sdr_gap_db=final_gap,
                        time_sdr_check_s=time.perf_counter() - t0, discrete_gap_db=discrete_gap)


@dataclass(frozen=True)
class _IterationRecord:
    """What a history row records besides the consistent step of the iteration.

    iteration: 0 for the start; accepted; evaluation: the evaluation shown (the candidate's, or the
    kept triple's when the candidate has none); surrogate_bps_hz: P3's last surrogate (None
    without); trust_region_m: the trust radius after the update (None without a trust region);
    time_p3_s, time_eval_s: wall times (s); p3_status: P3's status ("" without P3); note.
    """

    iteration: int
    accepted: bool
    evaluation: Evaluation
    surrogate_bps_hz: float | None
    trust_region_m: float | None
    time_p3_s: float
    time_eval_s: float
    p3_status: str
    note: str


def _history_row(step: ConsistentStep | None, record: _IterationRecord) -> dict:
    """One row of DesignResult.history from the iteration's consistent step (None when it had none:
    P2 and P1 then took no time and the P2 summary is NaN) and its record."""
    evaluation = record.evaluation
    row = {
        "iteration": record.iteration,
        "accepted": bool(record.accepted),
        "objective_bps_hz": getattr(evaluation, OBJECTIVE),
        "rate_nominal_bps_hz": evaluation.rate_nominal_bps_hz,
        "rate_per_slot_worst_bps_hz": evaluation.rate_per_slot_worst_bps_hz,
        "rate_static_worst_bps_hz": evaluation.rate_static_worst_bps_hz,
        "rate_mc_mean_bps_hz": evaluation.rate_mc_mean_bps_hz,
        "p3_surrogate_bps_hz": float("nan") if record.surrogate_bps_hz is None else float(record.surrogate_bps_hz),
        "p3_status": record.p3_status,
        "trust_region_m": float("nan") if record.trust_region_m is None else float(record.trust_region_m),
        "time_p1_s": 0.0 if step is None else step.time_p1_s,
        "time_p2_s": 0.0 if step is None else step.time_p2_s,
        "time_p3_s": record.time_p3_s,
        "time_eval_s": record.time_eval_s,
        "note": record.note,
        "objective_change_bps_hz": float("nan"),
    }
    row.update(_phase_summary(None if step is None else step.phase_design))
    return row
