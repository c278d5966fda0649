"""Tolerances of the P2 tests, each derived from the accuracy its solver states.

Relative tolerances are on a linear SINR (or SDR value); ``*_GAP_DB`` is the most negative
bound-minus-achieved gap (dB of SINR) that a bound computed to that relative accuracy can show,
10 log10(1 - rel).
"""

from __future__ import annotations

import inspect

import numpy as np

from irs_lib.solvers.phases.ipm import solve_p25_ipm
from irs_lib.solvers.phases.sdr import CLARABEL_OPTIONS, SCS_OPTIONS


def gap_db_allowance(rel: float) -> float:
    """10 log10(1 - rel) (< 0): the gap in dB of a bound that is low by the relative ``rel``."""
    return float(10.0 * np.log10(1.0 - rel))


def sinr(rate_bps_hz):
    """Linear SINR of a rate log2(1 + SINR) in bit/s/Hz (array-like)."""
    return 2.0 ** np.asarray(rate_bps_hz, dtype=float) - 1.0


#: Clarabel through cvxpy (P2.5, sdr.CLARABEL_OPTIONS: tol_gap_rel 1e-7): sdr.py records its value
#: within 8e-7 (relative, from below) of SCS at 1e-8, so a Clarabel value may be low by up to
#: 20 x its gap tolerance.
CLARABEL_REL = 20.0 * CLARABEL_OPTIONS["tol_gap_rel"]

#: SCS (the max-min SDR, sdr.SCS_OPTIONS): it stops when |primal - dual| <= eps_abs + eps_rel
#: max(|primal|, |dual|), on data scaled so that the value is >= 1 and near it (maxmin.py), so the
#: value is within eps_abs + eps_rel of the optimum, relatively.
SCS_REL = SCS_OPTIONS["eps_abs"] + SCS_OPTIONS["eps_rel"]
SCS_GAP_DB = gap_db_allowance(SCS_REL)

#: The structured IPM (ipm.py): its value is a dual bound certified by a Cholesky test, with the
#: status "optimal" when it is within 10 tol (relative) of the primal value of its V.
IPM_TOL = inspect.signature(solve_p25_ipm).parameters["tol"].default
IPM_REL = 10.0 * IPM_TOL
IPM_GAP_DB = gap_db_allowance(IPM_REL)

#: Monotone by construction, up to rounding: a ratio re-evaluated from phases that went through
#: theta = angle(s), s = e^{j theta} (and a renormalisation of |s|) moves by a few ulps per element,
#: relatively about M eps (M <= 101 here): 1e-12 in bit/s/Hz covers it.
ROUNDING_BPS_HZ = 1e-12
ROUNDING_REL = 1e-12
