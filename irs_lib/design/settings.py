"""The solver settings of a design run, built from the parameter file's ``design`` section (one place)."""

from __future__ import annotations

from irs_lib.config.schema import DesignParams
from irs_lib.solvers.phases.settings import P2Settings


def p2_settings(design_params: DesignParams, method: str | None = None) -> P2Settings:
    """The P2 settings of Algorithm 2 from ``params.design``: the method (``design.p2_method``, or
    ``method`` when given), ``design.mu1`` (bit/s/Hz), ``design.max_alpha_iterations`` and
    ``design.n_randomisations`` and ``design.phase_bits`` (null: continuous phases); every other setting
    keeps the default of :class:`P2Settings`."""
    return P2Settings(method=method or design_params.p2_method, mu1=design_params.mu1,
                      max_alpha_iterations=design_params.max_alpha_iterations,
                      n_randomisations=design_params.n_randomisations, phase_bits=design_params.phase_bits)
