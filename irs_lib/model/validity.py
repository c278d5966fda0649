"""How far each link of a design is from the far-field regime of eq. (7)-(8): the validity indicators.

Eq. (7)-(8) expand the path from a node at x to element l to first order about the reference element,

    |x - p_l| ~ d_xr - e . o_l,        d_xr = |x - q_r|, e = (x - q_r) / d_xr, o_l = p_l - q_r,

a plane wave across the array. For each link the indicators are (docs/model.md, "The far-field
assumption and where it fails"):

- its distance d_xr against the array's Fraunhofer distance d_F = 2 D^2 / lambda, D the aperture
  diagonal sqrt((Lx - 1)^2 + (Lz - 1)^2) d of the element centres (2.53 m and 32.2 m for the paper's
  10 x 10 array at d = lambda / 2);
- the largest phase error of the first-order expansion over the elements, computed exactly:
  max_l k0 | |x - p_l| - (d_xr - e . o_l) |, radians, not wrapped to [0, pi] (the size of the
  neglected path-length terms; pi / 8 at d_F for an aperture expanded about its centre, more here
  since the expansion is about a corner element).

The links: GN-IRS, jammer-centre-IRS and UAV-IRS at the slot where the UAV is closest to q_r.
:func:`far_field_validity` gives them for metrics.json; :func:`validity_warning` is the one line that
``python -m irs_lib solve`` prints when a far-field design has a link inside d_F.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.geometry import distance_m
from irs_lib.model.exact import element_positions
from irs_lib.model.system import System

LINK_NAMES = {"gn_irs": "GN-IRS", "jammer_center_irs": "jammer centre-IRS", "uav_irs_closest": "UAV-IRS"}


def aperture_diagonal_m(system: System) -> float:
    """D = sqrt((Lx - 1)^2 + (Lz - 1)^2) d, the diagonal of the grid of element centres, metres (0 without IRS)."""
    if system.irs_m is None:
        return 0.0
    return float(np.hypot(system.irs_lx - 1, system.irs_lz - 1) * system.element_spacing_m)


def fraunhofer_distance_m(system: System) -> float:
    """d_F = 2 D^2 / lambda with D :func:`aperture_diagonal_m`, metres."""
    return 2.0 * aperture_diagonal_m(system) ** 2 / system.wavelength_m


def first_order_phase_error_rad(system: System, node_m) -> np.ndarray:
    """max_l k0 | |x - p_l| - (d_xr - e . o_l) | for node(s) x: (..., 3) metres -> (...,) radians.

    The exact path lengths against the plane-wave ones of eq. (7)-(8), over the L elements.
    """
    node = np.asarray(node_m, dtype=float)
    pos = element_positions(system)                                     # (L, 3)
    offsets = pos - np.asarray(system.irs_m, dtype=float)               # o_l
    rel = node - system.irs_m
    d_xr = distance_m(node, system.irs_m)                               # (...,)
    e = rel / d_xr[..., None]
    plane = d_xr[..., None] - np.einsum("...k,lk->...l", e, offsets)    # (..., L)
    exact = distance_m(node[..., None, :], pos)
    return 2.0 * np.pi / system.wavelength_m * np.max(np.abs(exact - plane), axis=-1)


def far_field_validity(system: System, uav_m: np.ndarray) -> dict | None:
    """The far-field indicators of a design's links, JSON-ready (None without an IRS).

    uav_m: (N, 3) the UAV positions q[1..N], metres. Returns aperture_diagonal_m, fraunhofer_distance_m,
    and per link (``gn_irs``, ``jammer_center_irs``, ``uav_irs_closest`` with its 0-based ``slot``):
    distance_m, distance_over_fraunhofer, inside_fraunhofer (distance < d_F), max_phase_error_rad. One
    element has no aperture (d_F = 0): its ratio is None (null in JSON, which has no infinity) and no link
    is inside.
    """
    if system.irs_m is None or system.n_elements == 0:
        return None
    d_f = fraunhofer_distance_m(system)
    uav = np.asarray(uav_m, dtype=float)
    slot = int(np.argmin(distance_m(uav, system.irs_m)))
    nodes = {"gn_irs": system.gn_m, "jammer_center_irs": system.jammer_center_m, "uav_irs_closest": uav[slot]}
    links = {}
    for name, node in nodes.items():
        d = float(distance_m(node, system.irs_m))
        ratio = d / d_f if d_f > 0.0 else None         # one element: no aperture, no near field
        links[name] = {"distance_m": d, "distance_over_fraunhofer": ratio, "inside_fraunhofer": bool(d < d_f),
                       "max_phase_error_rad": float(first_order_phase_error_rad(system, node))}
    links["uav_irs_closest"]["slot"] = slot
    return {"aperture_diagonal_m": aperture_diagonal_m(system), "fraunhofer_distance_m": d_f, "links": links}


def validity_warning(system: System, validity: dict | None) -> str | None:
    """One line when a far-field design has a link inside the Fraunhofer distance, else None."""
    if validity is None or system.channel_model != "far_field":
        return None
    inside = [(name, v) for name, v in validity["links"].items() if v["inside_fraunhofer"]]
    if not inside:
        return None
    parts = ", ".join(f"{LINK_NAMES[name]} {v['distance_m']:.2f} m (phase error up to {v['max_phase_error_rad']:.2f} "
                      "rad)" for name, v in inside)
    return (f"warning: far-field design with links inside the array's Fraunhofer distance "
            f"{validity['fraunhofer_distance_m']:.1f} m: {parts}; scenario.channel_model=exact designs on the "
            "exact channel")
