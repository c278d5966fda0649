"""The expected cost of a sweep's point, by which the pools start the longest points first."""

from __future__ import annotations

import math


def expected_cost(params: dict) -> float:
    """A rough relative cost of computing the point of a sweep with the resolved parameter mapping ``params``
    (or of certifying its design), only to start the longest points first: a pool that takes the points in
    their file order can end with one worker on a long point while the others idle.

    Factors fitted (least squares on the logarithm) to the per-point wall times of a whole paper run, not a
    model of the algorithms: an IRS of L elements ((1 + L/10)^0.7: Algorithm 1's P2 and the certification grow
    with L), a jammer region of non-zero radius (x4: the sampled search and the branch and bound; D_m = 0 is
    one position), an IRS within 2 D_m of the region's centre (x1.7, the IRS-M deployment: the reflected
    jamming varies fastest there, and under the exact channel x2.7 more), the max-min phases (x2.3), fixed
    random phases (x10: their static search runs to its budget), K jammers (K^0.8) and b-bit phases (x2).
    Only the order of submission depends on it; every point's numbers are its own (each runs alone, seeded
    by its parameters)."""
    scenario, design = params["scenario"], params["design"]
    irs = scenario.get("irs")
    radius = float(scenario["jammer_radius_m"])
    cost = (1.0 + (irs.get("lx") or 1) * (irs.get("lz") or 1) / 10.0) ** 0.7 if irs else 1.0
    if radius > 0:
        cost *= 4.0
        near = irs is not None and math.dist(irs["position_m"], scenario["jammer_center_m"]) <= 2.0 * radius
        if near:
            cost *= 1.7 * (2.7 if scenario.get("channel_model") == "exact" else 1.0)
    if design.get("p2_method") == "maxmin":
        cost *= 2.3
    if design.get("scheme") == "random_phases":
        cost *= 10.0
    cost *= max(1, len(scenario.get("jammers") or ())) ** 0.8
    if design.get("phase_bits") is not None:
        cost *= 2.0
    return cost
