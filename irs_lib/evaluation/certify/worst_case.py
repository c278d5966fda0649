"""Both certificates of one design, consistent by construction:
per-slot lower bound <= per-slot worst <= static worst."""

from __future__ import annotations

import numpy as np

from irs_lib.evaluation.certify.certificates import PerSlotCertificate, WorstCaseCertificate
from irs_lib.evaluation.certify.gain_bound import gains_at
from irs_lib.evaluation.certify.per_slot import per_slot_certificate
from irs_lib.evaluation.certify.problem import default_seeds, prepare
from irs_lib.evaluation.certify.settings import CertifySettings
from irs_lib.evaluation.certify.static import static_certificate
from irs_lib.model.system import System


def certify_worst_case(system: System, uav_m, theta, p_w, g0, settings: CertifySettings | None = None, *,
                       seed_points_m=None) -> WorstCaseCertificate:
    """Both certificates: the per-slot search first, then the static one seeded with the per-slot worst
    positions and capped by the per-slot certified gains (no box's bound on g_n exceeds g_n's certified sup
    over the region); the static position is finally offered to every slot, so that
    per_slot.rate_lower_bound <= per_slot.worst_rate (mean) <= static.worst_rate holds exactly.

    Arguments as :func:`irs_lib.evaluation.certify.per_slot.certify_per_slot`; seed_points_m: (K, 3)
    positions for both searches (default: deterministic samples)."""
    problem = prepare(system, uav_m, theta, p_w, g0, settings)
    per_slot = per_slot_certificate(problem, seed_points_m)
    region = problem.region
    base = (default_seeds(region, problem.settings) if seed_points_m is None or region.radius_m == 0.0
            else np.asarray(seed_points_m, dtype=float))
    static = static_certificate(problem, np.concatenate([base.reshape(-1, 3), per_slot.worst_jammer_m]),
                                per_slot.gain_upper_bound)
    # the static position is admissible: a candidate of every slot
    n, slots = problem.n_slots, problem.slots
    g_static = gains_at(problem.model, slots, np.repeat(static.jammer_m[None, :], n, axis=0), problem.chunk)
    better = g_static > per_slot.worst_gain
    gain = np.where(better, g_static, per_slot.worst_gain)
    point = np.where(better[:, None], static.jammer_m[None, :], per_slot.worst_jammer_m)
    gain_ub = np.maximum(per_slot.gain_upper_bound, gain)
    worst_rate = problem.rates.rate(slots, gain)
    rate_lb = problem.rates.rate(slots, gain_ub)
    per_slot = PerSlotCertificate(
        worst_gain=gain, worst_jammer_m=point, gain_upper_bound=gain_ub, worst_rate_bps_hz=worst_rate,
        rate_lower_bound_bps_hz=rate_lb, boxes_explored=per_slot.boxes_explored, iterations=per_slot.iterations,
        slot_converged=worst_rate - rate_lb <= problem.settings.tolerance_bps_hz,
        tolerance_bps_hz=per_slot.tolerance_bps_hz,
    )
    return WorstCaseCertificate(per_slot=per_slot, static=static)
