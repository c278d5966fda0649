"""A new benchmark scheme in a few lines: fly to the point above the GN, hover, fly on; phases
co-phased with the GN's direct path (no jammer awareness); power by P1 against the sampled jammer.

Use it from any script or notebook::

    import examples.hover_above_gn            # registers the scheme "hover_gn_aligned"
    from irs_lib.config.loading import load_params
    from irs_lib.design.schemes import run_scheme
    run = run_scheme(load_params("params/smoke.yaml", ["design.scheme=hover_gn_aligned"]))
    print(run.metrics()["rate_per_slot_worst_bps_hz"])

Nothing in the design loop changes: the scheme is a Designer with a fixed trajectory and fixed
phases, so Algorithm 2 only runs P1, and the evaluator scores the result like every other scheme.
"""

from __future__ import annotations

from irs_lib.config.schema import Params
from irs_lib.design.ao import Designer
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.design.schemes import SCHEME_BUILDERS, register_scheme
from irs_lib.model.gains import aligned_phases, link_vectors
from irs_lib.model.system import System

NAME = "hover_gn_aligned"


def hover_gn_aligned(params: Params, system: System, faults) -> tuple[Designer, System]:
    """The Designer of the scheme and the system it designs for (the true one)."""
    q = initial_trajectory(system, "via_gn")                      # q0 -> above the GN, hover, -> qN
    theta = aligned_phases(link_vectors(system, q[1:], system.gn_m))  # (N, L): every GN path co-phased
    return Designer(params, system, faults=faults, fixed_trajectory=q, fixed_theta=theta), system


if NAME not in SCHEME_BUILDERS:
    register_scheme(NAME, hover_gn_aligned)
