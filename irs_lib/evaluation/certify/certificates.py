"""The certificates the branch and bound returns: per slot, static, and both for one design."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PerSlotCertificate:
    """Per-slot worst case with its certificate; arrays have shape (N,), positions (N, 3) metres.

    worst_gain / worst_jammer_m: the largest jamming gain found at an admissible position (linear).
    gain_upper_bound: certified sup of g_n over the admissible region (linear).
    worst_rate_bps_hz = r_n(worst_gain) >= the true per-slot worst rate >= rate_lower_bound_bps_hz
    = r_n(gain_upper_bound). slot_converged[n]: the bracket of slot n is <= tolerance_bps_hz.
    boxes_explored: boxes bounded for the slot; iterations: rounds of the vectorised loop in which
    the slot had boxes split.
    """

    worst_gain: np.ndarray
    worst_jammer_m: np.ndarray
    gain_upper_bound: np.ndarray
    worst_rate_bps_hz: np.ndarray
    rate_lower_bound_bps_hz: np.ndarray
    boxes_explored: np.ndarray
    iterations: np.ndarray
    slot_converged: np.ndarray
    tolerance_bps_hz: float

    @property
    def converged(self) -> bool:
        """True when every slot's bracket is within the tolerance."""
        return bool(np.all(self.slot_converged))

    @property
    def bracket_bps_hz(self) -> np.ndarray:
        """worst_rate - rate_lower_bound per slot, (N,), >= 0."""
        return self.worst_rate_bps_hz - self.rate_lower_bound_bps_hz

    @property
    def mean_worst_rate_bps_hz(self) -> float:
        """(1/N) sum_n of the found per-slot worst rates."""
        return float(np.mean(self.worst_rate_bps_hz))

    @property
    def mean_rate_lower_bound_bps_hz(self) -> float:
        """(1/N) sum_n of the certified per-slot lower bounds."""
        return float(np.mean(self.rate_lower_bound_bps_hz))


@dataclass(frozen=True)
class StaticCertificate:
    """One jammer position for the whole flight minimising the average rate, with its certificate.

    jammer_m (3,) metres: the admissible position found; worst_rate_bps_hz: the average rate there;
    rate_lower_bound_bps_hz: certified lower bound on min_x (1/N) sum_n r_n(x); converged: the
    bracket is <= tolerance_bps_hz. boxes_explored: boxes bounded (each for all N slots);
    iterations: rounds of the vectorised loop.
    """

    jammer_m: np.ndarray
    worst_rate_bps_hz: float
    rate_lower_bound_bps_hz: float
    boxes_explored: int
    iterations: int
    converged: bool
    tolerance_bps_hz: float

    @property
    def bracket_bps_hz(self) -> float:
        return self.worst_rate_bps_hz - self.rate_lower_bound_bps_hz


@dataclass(frozen=True)
class WorstCaseCertificate:
    """Both certificates of one design; by construction lower bound <= per-slot worst <= static worst."""

    per_slot: PerSlotCertificate
    static: StaticCertificate
