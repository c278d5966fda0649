"""The jammer's location uncertainty (eq. 1-2) and its admissible region.

The jammer lies in the hemisphere {c + D : |D| <= D_m, D_z >= 0} around the nominal centre c. The
channel models break down next to the IRS (the reflected jamming grows like 1 / d_mr), so the
admissible region also excludes open balls of radius r_min = ``jammer_irs_min_distance_m``
(docs/admissible_region.md), placed by ``System.jammer_exclusion``:

- ``reference_element``: one ball about the reference element q_r, the far-field model's region (its
  gain depends on the jammer-IRS geometry only through d_mr and the direction cosines seen from q_r);
- ``every_element``: one ball about every element p_l, the exact model's region (its gain grows like
  1 / d_mr,l next to each element, and the ball about q_r leaves the far elements admissible).

All samplers are deterministic given their ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError, RegionError
from irs_lib.core.geometry import (
    distance_m,
    hemisphere_closest_distance_m,
    hemisphere_farthest_distance_m,
)
from irs_lib.model.exact import element_positions
from irs_lib.model.system import System

JAMMER_EXCLUSIONS = ("reference_element", "every_element")

# The one tolerance of every admissibility test, metres: it absorbs the rounding of positions computed on the
# region's boundary (a few units in the last place of coordinates up to ~1e5 m) and nothing more. The certified
# evaluator projects every position it reports onto the region, so those lie inside up to that rounding.
ADMISSIBLE_TOL_M = 1e-10
# the margin of the admissibility test's shortcut for points far from every element (JammerRegion.admissible):
# 10^4 times the tolerance, far above the rounding of distances of up to ~1e5 m
FAR_MARGIN_M = 1e-6


def _upper_directions(n: int, rng: np.random.Generator) -> np.ndarray:
    """n unit vectors uniform on the upper half sphere (z >= 0): (n, 3)."""
    z = rng.uniform(0.0, 1.0, n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    r = np.sqrt(np.maximum(1.0 - z**2, 0.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


@dataclass(frozen=True)
class JammerRegion:
    """Admissible jammer positions: hemisphere minus the IRS exclusion balls.

    center_m: (3,) nominal centre; radius_m: D_m; irs_m: (3,) or None (the reference element q_r);
    min_irs_distance_m: exclusion radius r_min; exclusion_centers_m: (K, 3) centres of the exclusion
    balls, metres, or None for the one ball about ``irs_m`` (``every_element``: the L element positions,
    q_r among them).
    """

    center_m: np.ndarray
    radius_m: float
    irs_m: np.ndarray | None
    min_irs_distance_m: float
    exclusion_centers_m: np.ndarray | None = None

    @classmethod
    def from_system(cls, system: System) -> "JammerRegion":
        """The system's region: the exclusion balls placed by ``System.jammer_exclusion``, which the channel
        model sets (``every_element`` under ``exact``, :mod:`irs_lib.model.channel_model`)."""
        if system.jammer_exclusion not in JAMMER_EXCLUSIONS:
            raise ConfigError(f"jammer_exclusion must be one of {', '.join(JAMMER_EXCLUSIONS)}, "
                              f"got {system.jammer_exclusion!r}")
        every = system.jammer_exclusion == "every_element" and system.irs_m is not None
        return cls(
            center_m=np.asarray(system.jammer_center_m, dtype=float),
            radius_m=float(system.jammer_radius_m),
            irs_m=None if system.irs_m is None else np.asarray(system.irs_m, dtype=float),
            min_irs_distance_m=float(system.jammer_irs_min_distance_m),
            exclusion_centers_m=element_positions(system) if every else None,
        )

    @property
    def excludes(self) -> bool:
        return self.irs_m is not None and self.min_irs_distance_m > 0.0

    @property
    def every_element(self) -> bool:
        """Whether the balls sit about several centres (the elements), not about q_r alone."""
        return self.exclusion_centers_m is not None

    @property
    def centers_m(self) -> np.ndarray:
        """(K, 3) centres of the exclusion balls, metres ((0, 3) without an IRS)."""
        if self.irs_m is None:
            return np.zeros((0, 3))
        return self.exclusion_centers_m if self.every_element else self.irs_m[None, :]

    def exclusion_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Distance from each point (..., 3) to the nearest exclusion centre, (...,) metres."""
        if not self.every_element:
            return distance_m(points_m, self.irs_m)
        return np.min(distance_m(np.asarray(points_m, dtype=float)[..., None, :], self.exclusion_centers_m), axis=-1)

    def in_hemisphere(self, points_m: np.ndarray) -> np.ndarray:
        """Boolean mask (...,): |x - c| <= D_m and x_z >= c_z, each within ADMISSIBLE_TOL_M."""
        rel = np.asarray(points_m, dtype=float) - self.center_m
        r = np.sqrt(np.einsum("...k,...k->...", rel, rel))
        return (r <= self.radius_m + ADMISSIBLE_TOL_M) & (rel[..., 2] >= -ADMISSIBLE_TOL_M)

    def admissible(self, points_m: np.ndarray) -> np.ndarray:
        """Boolean mask (...,): inside the hemisphere and at least the minimum distance from the IRS, each
        within ADMISSIBLE_TOL_M."""
        ok = self.in_hemisphere(points_m)
        if self.excludes:
            limit = self.min_irs_distance_m - ADMISSIBLE_TOL_M
            ok &= (self._clear_of_every_element(points_m, limit) if self.every_element
                   else distance_m(points_m, self.irs_m) >= limit)
        return ok

    def _clear_of_every_element(self, points_m: np.ndarray, limit_m: float) -> np.ndarray:
        """``exclusion_distance_m(points_m) >= limit_m``, (...,) bool, with the L element distances formed only for
        the points near the array. A point more than ``limit_m`` + FAR_MARGIN_M beyond the smallest ball about the
        elements' bounding-box centre that holds them all is at least that far from each element (triangle
        inequality); the margin is far above the distances' rounding, so the answer is the full test's."""
        pts = np.asarray(points_m, dtype=float)
        flat = pts.reshape(-1, 3)
        centres = self.exclusion_centers_m
        middle = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
        reach = float(np.max(distance_m(centres, middle)))
        clear = distance_m(flat, middle) - reach >= limit_m + FAR_MARGIN_M
        near = ~clear
        if near.any():
            clear[near] = self.exclusion_distance_m(flat[near]) >= limit_m
        return clear.reshape(pts.shape[:-1])

    def project_to_hemisphere(self, points_m: np.ndarray) -> np.ndarray:
        """Nearest point of the hemisphere (clip z to the base, then the radius): exact for a convex set."""
        rel = np.asarray(points_m, dtype=float) - self.center_m
        rel = rel.copy()
        rel[..., 2] = np.maximum(rel[..., 2], 0.0)
        r = np.sqrt(np.einsum("...k,...k->...", rel, rel))
        scale = np.where(r > self.radius_m, self.radius_m / np.maximum(r, 1e-300), 1.0)
        return self.center_m + rel * scale[..., None]

    # -- samplers -------------------------------------------------------------------------------
    def _rejection(self, draw, n: int, rng: np.random.Generator) -> np.ndarray:
        out, have, tries = [], 0, 0
        while have < n:
            batch = draw(max(2 * (n - have), 16), rng)
            batch = batch[self.admissible(batch)]
            out.append(batch)
            have += len(batch)
            tries += 1
            if tries > 200:
                raise RegionError(
                    f"the admissible jammer region is (nearly) empty: {tries} batches of draws gave {have} of {n} "
                    f"positions outside the exclusion ball; lower evaluation.jammer_irs_min_distance_m "
                    f"(now {self.min_irs_distance_m} m)")
        return np.concatenate(out)[:n]

    def sample_volume(self, n: int, rng: np.random.Generator, include_center: bool = True) -> np.ndarray:
        """n positions uniform in the admissible volume, (n, 3); the first is the centre if asked."""
        if self.radius_m == 0.0:
            return np.repeat(self.center_m[None, :], n, axis=0)
        k = n - 1 if include_center else n

        def draw(m, g):
            r = self.radius_m * g.uniform(0.0, 1.0, m) ** (1.0 / 3.0)
            return self.center_m + r[:, None] * _upper_directions(m, g)

        pts = self._rejection(draw, k, rng) if k > 0 else np.zeros((0, 3))
        if include_center:
            pts = np.concatenate([self.center_m[None, :], pts])
        return pts

    def sample_cap(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n positions uniform on the curved surface |D| = D_m, D_z >= 0 (admissible part)."""
        return self._rejection(lambda m, g: self.center_m + self.radius_m * _upper_directions(m, g), n, rng)

    def sample_base(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n positions uniform on the base disc D_z = 0 (admissible part)."""

        def draw(m, g):
            r = self.radius_m * np.sqrt(g.uniform(0.0, 1.0, m))
            phi = g.uniform(0.0, 2.0 * np.pi, m)
            return self.center_m + np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros(m)], axis=-1)

        return self._rejection(draw, n, rng)

    def sample_exclusion_sphere(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Up to n admissible positions on the exclusion spheres (may be fewer, or none): on the one sphere about
        the IRS, or on the spheres about the elements (each draw on a centre drawn uniformly)."""
        if not self.excludes or n == 0:
            return np.zeros((0, 3))
        v = rng.normal(size=(8 * n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        centres = self.irs_m
        if self.every_element:
            centres = self.exclusion_centers_m[rng.integers(0, len(self.exclusion_centers_m), size=8 * n)]
        pts = centres + self.min_irs_distance_m * v
        return pts[self.admissible(pts)][:n]

    # -- distances ------------------------------------------------------------------------------
    def closest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Lower bound on the distance from each point to any admissible jammer (exact to the hemisphere)."""
        return hemisphere_closest_distance_m(points_m, self.center_m, self.radius_m)

    def farthest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Upper bound on the distance from each point to any admissible jammer (exact to the hemisphere)."""
        return hemisphere_farthest_distance_m(points_m, self.center_m, self.radius_m)

    def closest_irs_distance_m(self) -> float:
        """Lower bound on the jammer-IRS (reference element) distance over the admissible region (inf without
        IRS); q_r is one of the exclusion centres under either exclusion."""
        if self.irs_m is None:
            return float("inf")
        return float(max(self.closest_distance_m(self.irs_m), self.min_irs_distance_m if self.excludes else 0.0))


def same_admissible_region(system: System, min_irs_distance_m: float) -> bool:
    """Whether the admissible region with one exclusion ball of radius ``min_irs_distance_m`` (m) about the
    IRS's reference element is the system's own: the radii are equal and the system's ball is that one, or
    there is no IRS, or no open ball of either region reaches the hemisphere (each radius at most its
    centre's distance to it)."""
    own = system.jammer_irs_min_distance_m
    if system.irs_m is None or (min_irs_distance_m == own and system.jammer_exclusion == "reference_element"):
        return True
    centres = JammerRegion.from_system(system).centers_m
    reach = float(np.min(hemisphere_closest_distance_m(centres, system.jammer_center_m, system.jammer_radius_m)))
    return reach >= max(float(min_irs_distance_m), own)


def admissible_fraction(center_m, radius_m: float, irs_m, min_irs_distance_m: float, n_points: int = 20_000,
                        exclusion_offsets_m=None) -> float:
    """Share of the hemisphere's volume that is admissible (outside the exclusion balls), estimated on
    n_points fixed pseudo-random points (the same every call): 1.0 without an IRS or exclusion.
    exclusion_offsets_m: (K, 3) the balls' centres relative to ``irs_m`` (the elements' offsets for
    ``every_element``), metres; None for the one ball about ``irs_m``."""
    if irs_m is None or min_irs_distance_m <= 0.0 or radius_m == 0.0:
        return 1.0
    rng = np.random.default_rng(0)
    r = radius_m * rng.uniform(0.0, 1.0, n_points) ** (1.0 / 3.0)
    pts = np.asarray(center_m, dtype=float) + r[:, None] * _upper_directions(n_points, rng)
    irs = np.asarray(irs_m, dtype=float)
    if exclusion_offsets_m is None:
        return float(np.mean(distance_m(pts, irs) >= min_irs_distance_m))
    centres = irs + np.asarray(exclusion_offsets_m, dtype=float)
    return float(np.mean(np.min(distance_m(pts[:, None, :], centres), axis=1) >= min_irs_distance_m))


def design_samples(system: System, n_samples: int, seed: int) -> np.ndarray:
    """The T jammer positions of Algorithm 1: the centre and T - 1 uniform admissible positions, (T, 3).

    With D_m = 0 every sample would be the centre, so the one position is returned, (1, 3).
    """
    region = JammerRegion.from_system(system)
    if region.radius_m == 0.0:
        return region.center_m[None, :].copy()
    return region.sample_volume(n_samples, np.random.default_rng(seed), include_center=True)


def design_sample_groups(system: System, n_samples: int, seed: int) -> list[np.ndarray]:
    """The design samples of every jammer, one (T_k, 3) array each (its own region, the same exclusion):
    jammer 0's are :func:`design_samples` with ``seed`` (the one-jammer case unchanged), jammer k's come from
    ``numpy.random.default_rng([seed, k])``."""
    views = system.jammer_views()
    groups = [design_samples(views[0], n_samples, seed)]
    for k, view in enumerate(views[1:], start=1):
        region = JammerRegion.from_system(view)
        if region.radius_m == 0.0:
            groups.append(region.center_m[None, :].copy())
        else:
            groups.append(region.sample_volume(n_samples, np.random.default_rng([seed, k]), include_center=True))
    return groups
