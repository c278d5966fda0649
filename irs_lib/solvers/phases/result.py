"""Result type shared by the solvers of the semidefinite relaxation (P2.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SdrResult:
    """Solution of the Charnes-Cooper SDR (P2.5) of one slot.

    Attributes
    ----------
    value: optimal value of P2.5, i.e. an upper bound on the SINR of P2.3 (linear, dimensionless),
        in the units of the data the caller passed (the SINR is scale-free).
    V: (L+1, L+1) complex Hermitian PSD matrix, V = V_tilde / k, diag(V) = 1 (the relaxed v v^H).
    k: the Charnes-Cooper scale (in the caller's units of 1/noise).
    status: solver status string; "optimal" when solved to tolerance.
    duality_gap: |primal - dual| / max(1, |primal|) at exit (NaN when the solver does not give it).
    iterations: solver iterations (-1 when unknown).
    solve_time_s: wall time of the solve, seconds.
    """

    value: float
    V: np.ndarray
    k: float
    status: str
    duality_gap: float = float("nan")
    iterations: int = -1
    solve_time_s: float = float("nan")
