"""The design variables of one run: trajectory, power and IRS phases (the triple (Q, P, Gamma))."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import SolutionError
from irs_lib.model.system import System


@dataclass(frozen=True)
class Solution:
    """A design: trajectory q (N+1, 3) m, power p (N,) W, phases theta (N, L) rad."""

    q_m: np.ndarray
    p_w: np.ndarray
    theta: np.ndarray

    @property
    def n_slots(self) -> int:
        return int(self.p_w.shape[0])

    @property
    def uav_m(self) -> np.ndarray:
        """UAV positions of slots 1..N: q[1:], (N, 3)."""
        return self.q_m[1:]

    def validate(self, system: System) -> "Solution":
        """Raise SolutionError unless shapes and dtypes match the system."""
        n, L = system.n_slots, system.n_elements
        for name, arr, shape in (("q", self.q_m, (n + 1, 3)), ("p", self.p_w, (n,)), ("theta", self.theta, (n, L))):
            if not isinstance(arr, np.ndarray) or arr.dtype != np.float64:
                raise SolutionError(f"{name}: expected a float64 array, got {getattr(arr, 'dtype', type(arr))}")
            if arr.shape != shape:
                raise SolutionError(f"{name}: expected shape {shape}, got {arr.shape}")
        return self

    def arrays(self) -> dict[str, np.ndarray]:
        return {"q": self.q_m, "p": self.p_w, "theta": self.theta}

    def same_as(self, other: "Solution") -> bool:
        """Whether ``other`` holds exactly these numbers (every array equal element by element, same shapes)."""
        return all(a.shape == b.shape and np.array_equal(a, b)
                   for a, b in zip(self.arrays().values(), other.arrays().values()))
