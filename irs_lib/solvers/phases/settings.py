"""The settings of one P2 design (:func:`irs_lib.solvers.phases.algorithm1.design_phases`), checked in one place.

Algorithm 2 builds them from the parameter file's ``design`` section
(:func:`irs_lib.design.settings.p2_settings`); a direct caller constructs :class:`P2Settings` itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.solvers.phases.discrete import check_phase_bits
from irs_lib.solvers.phases.methods import DISCRETE_P2_METHODS, P2_METHODS

#: The P2.5 solvers that can compute the SDR bounds of ``P2Settings.sdr_slots``.
BOUND_METHODS = ("sdr", "sdr_fast")


def _integer(name: str, value, low: int) -> int:
    """value as an int >= low, or a ConfigError naming P2Settings.<name> and the allowed range."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ConfigError(f"P2Settings.{name} must be an integer >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class P2Settings:
    """How P2 is solved for every slot of a design.

    method: one of :data:`irs_lib.solvers.phases.methods.P2_METHODS` (module docstring of
        :mod:`irs_lib.solvers.phases.algorithm1`).
    mu1: stopping tolerance of Algorithm 1 on R_irs, bit/s/Hz, > 0 (the paper's 1e-3).
    max_alpha_iterations: cap on Algorithm 1's iterations, >= 1.
    n_randomisations: Gaussian randomisations of the SDR recovery ("sdr", "sdr_fast"), >= 0.
    sdr_solver: the cvxpy solver of "sdr" and of the bounds with bound_method "sdr" (an installed one).
    sdr_slots: slot indices (each >= 0; below N, checked by design_phases) on which P2.5 is also
        solved with the final alpha (for "bcd", "maxmin", "align", "random"), recorded in
        PhaseDesign.sdr_bound_bps_hz; None: none.
    bound_method: the P2.5 solver of those bounds, "sdr" (cvxpy with sdr_solver; O(L^6) a
        factorisation) or "sdr_fast" (:mod:`irs_lib.solvers.phases.ipm`, O(L^3) an iteration).
    bcd_tol: relative improvement of one sweep below which the coordinate ascent stops, >= 0.
    bcd_max_sweeps: cap on its sweeps, >= 1.
    maxmin_extra_starts: "maxmin" only: P2.3 solutions against the samples that jam hardest at
        Algorithm 1's phases, as further starts of the refinement, >= 0 (each multiplies its cost).
    phase_bits: None (continuous phases) or b in 1..8: every phase on the alphabet {2 pi k / 2^b},
        P2.3 solved over it after the continuous method (:mod:`irs_lib.solvers.phases.discrete`);
        only with the methods of :data:`irs_lib.solvers.phases.methods.DISCRETE_P2_METHODS`.
    """

    method: str = "bcd"
    mu1: float = 1e-3
    max_alpha_iterations: int = 50
    n_randomisations: int = 100
    sdr_solver: str = "CLARABEL"
    sdr_slots: tuple[int, ...] | None = None
    bound_method: str = "sdr"
    bcd_tol: float = 1e-9
    bcd_max_sweeps: int = 500
    maxmin_extra_starts: int = 0
    phase_bits: int | None = None

    def __post_init__(self):
        if self.method not in P2_METHODS:
            raise ConfigError(f"P2Settings.method must be one of {P2_METHODS}, got {self.method!r}")
        if self.bound_method not in BOUND_METHODS:
            raise ConfigError(f"P2Settings.bound_method must be one of {BOUND_METHODS}, got {self.bound_method!r}")
        if not _finite_number(self.mu1) or not self.mu1 > 0:
            raise ConfigError(f"P2Settings.mu1 must be a finite number > 0 (bit/s/Hz), got {self.mu1!r}")
        if not _finite_number(self.bcd_tol) or not self.bcd_tol >= 0:
            raise ConfigError(f"P2Settings.bcd_tol must be a finite number >= 0, got {self.bcd_tol!r}")
        for name, low in (("max_alpha_iterations", 1), ("n_randomisations", 0), ("bcd_max_sweeps", 1),
                          ("maxmin_extra_starts", 0)):
            object.__setattr__(self, name, _integer(name, getattr(self, name), low))
        if self.phase_bits is not None:
            object.__setattr__(self, "phase_bits", check_phase_bits(self.phase_bits, "P2Settings.phase_bits"))
            if self.method not in DISCRETE_P2_METHODS:
                raise ConfigError(f"P2Settings.phase_bits needs a method of {DISCRETE_P2_METHODS}, got {self.method!r}")
        installed = tuple(cp.installed_solvers())
        if self.sdr_solver not in installed:
            raise ConfigError(f"P2Settings.sdr_solver must be an installed cvxpy solver {installed}, "
                              f"got {self.sdr_solver!r}")
        if self.sdr_slots is not None:
            slots = tuple(np.asarray(list(self.sdr_slots)).reshape(-1).tolist())
            if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in slots):
                raise ConfigError(f"P2Settings.sdr_slots must be slot indices >= 0, got {self.sdr_slots!r}")
            object.__setattr__(self, "sdr_slots", slots)

    def sdr_slot_indices(self, n_slots: int) -> np.ndarray | None:
        """sdr_slots as an index array (k,), or None; a ConfigError when one is not below n_slots."""
        if self.sdr_slots is None:
            return None
        idx = np.asarray(self.sdr_slots, dtype=int).reshape(-1)
        if np.any(idx >= n_slots):
            raise ConfigError(f"P2Settings.sdr_slots must lie in [0, N) = [0, {n_slots}), got {list(self.sdr_slots)}")
        return idx


def _finite_number(value) -> bool:
    numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    return numeric and math.isfinite(value)
