"""One design to certify: the validated inputs, its channel model and rates, and the seed positions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import CertificationError, ConfigError
from irs_lib.evaluation.certify.boxes import onto_region, project_admissible
from irs_lib.evaluation.certify.exact import ExactGain
from irs_lib.evaluation.certify.far_field import FarFieldGain
from irs_lib.evaluation.certify.gain_bound import CASCADE_SIGN, GainBound
from irs_lib.evaluation.certify.rates import SlotRates
from irs_lib.evaluation.certify.settings import CertifySettings
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System

GAIN_BOUNDS = {"far_field": FarFieldGain, "exact": ExactGain}    # channel model -> its GainBound


def check_certifiable(system: System) -> None:
    """Refuse, before any work, a system whose channel model or cascade convention has no certified bound:
    raises CertificationError naming it (every model of :data:`GAIN_BOUNDS` is certified under both
    conventions, CASCADE_SIGN)."""
    if system.channel_model not in GAIN_BOUNDS:
        raise CertificationError(f"scenario.channel_model = {system.channel_model!r}: the certified evaluator has no "
                                 f"bound for this channel model (certified: {', '.join(GAIN_BOUNDS)})")
    if system.cascade_convention not in CASCADE_SIGN:
        raise CertificationError(f"scenario.cascade_convention = {system.cascade_convention!r}: the certified "
                                 f"evaluator has no bound for it (certified: {', '.join(CASCADE_SIGN)})")


def gain_bound_for(system: System, uav_m: np.ndarray, theta: np.ndarray) -> GainBound:
    """The :class:`GainBound` of one design under ``system.channel_model`` (each class reads the cascade
    convention itself): uav_m (N, 3) metres, theta (N, L) rad. Without an IRS both models are the direct
    path alone (the far-field class). Raises CertificationError for a model or convention without a bound
    (:func:`check_certifiable`)."""
    check_certifiable(system)
    if system.irs_m is None or system.n_elements == 0:
        return FarFieldGain.from_design(system, uav_m, theta)
    return GAIN_BOUNDS[system.channel_model].from_design(system, uav_m, theta)


@dataclass(frozen=True)
class Problem:
    """A validated design of N slots: uav_m (N, 3) metres, its gain model (the system's channel model and
    cascade convention, :func:`gain_bound_for`), its rates, the chunk size in (slot, box) pairs and the
    settings."""

    uav_m: np.ndarray
    model: GainBound
    rates: SlotRates
    chunk: int
    settings: CertifySettings

    @property
    def n_slots(self) -> int:
        return len(self.uav_m)

    @property
    def slots(self) -> np.ndarray:
        """0, ..., N - 1."""
        return np.arange(len(self.uav_m))

    @property
    def region(self) -> JammerRegion:
        return self.model.region


def prepare(system: System, uav_m, theta, p_w, g0, settings: CertifySettings | None,
            background_w=None) -> Problem:
    """Check one design and precompute what the searches read.

    uav_m (N, 3) metres: q[1..N]; theta (N, L) rad; p_w (N,) W; g0 (N,) linear signal gain.
    background_w: None, or (N,) W of interference added to the noise (the other jammers' when one of several
    jammers is searched). Raises ConfigError naming the argument when one is malformed or a UAV lies in the
    hemisphere.
    """
    settings = CertifySettings() if settings is None else settings
    uav, theta, p, g0 = _check_design(system, uav_m, theta, p_w, g0)
    model = gain_bound_for(system, uav, theta)
    noise = float(system.noise_w)
    if background_w is not None:
        background = np.asarray(background_w, dtype=float)
        if background.shape != (len(uav),) or not np.all(np.isfinite(background)) or np.any(background < 0.0):
            raise ConfigError(f"background_w: expected a finite, non-negative ({len(uav)},) array, "
                              f"got shape {background.shape}")
        noise = noise + background
    rates = SlotRates(p * g0, float(system.jammer_power_w), noise)
    rows = model.n_elements * getattr(model, "rows_per_pair", 1)        # length-L rows a pair holds
    return Problem(uav, model, rates, settings.chunk_for(rows), settings)


def _check_design(system: System, uav_m, theta, p_w, g0):
    uav = np.asarray(uav_m, dtype=float)
    if uav.ndim != 2 or uav.shape[1] != 3 or len(uav) == 0 or not np.all(np.isfinite(uav)):
        raise ConfigError(f"uav_m: expected a finite (N, 3) array with N >= 1, got shape {uav.shape}")
    n = len(uav)
    n_el = int(system.n_elements)
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (n, n_el) or not np.all(np.isfinite(theta)):
        raise ConfigError(f"theta: expected a finite ({n}, {n_el}) array (N slots, L elements), "
                          f"got shape {theta.shape}")
    arrays = []
    for name, arr in (("p_w", p_w), ("g0", g0)):
        a = np.asarray(arr, dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a < 0.0):
            raise ConfigError(f"{name}: expected a finite, non-negative ({n},) array, got shape {a.shape}")
        arrays.append(a)
    region = JammerRegion.from_system(system)
    if np.any(region.closest_distance_m(uav) <= 0.0):
        raise ConfigError("uav_m: a UAV position lies in the jammer's hemisphere (the jamming gain is unbounded there)")
    return uav, theta, arrays[0], arrays[1]


def default_seeds(region: JammerRegion, settings: CertifySettings) -> np.ndarray:
    """Deterministic seed positions: volume, cap, base and exclusion-sphere samples, (K, 3) metres
    (settings.seed_samples of each, from settings.seed)."""
    rng = np.random.default_rng(settings.seed)
    k = settings.seed_samples
    return np.concatenate([region.sample_volume(k, rng, include_center=True), region.sample_cap(k, rng),
                           region.sample_base(k, rng), region.sample_exclusion_sphere(k, rng)])


def slot_seeds(problem: Problem, seed_points_m) -> np.ndarray:
    """Seeds per slot, (N, K + 1, 3): the given ((K, 3) for all slots or (N, K, 3)) or default ones,
    plus each slot's closest admissible point to its UAV. Seeds admissible within the region's tolerance
    are projected onto the region (:func:`onto_region`); the others are evaluated as -inf."""
    region, n = problem.region, problem.n_slots
    if seed_points_m is None:
        default = onto_region(region, default_seeds(region, problem.settings))[0]
        seeds = np.broadcast_to(default, (n,) + default.shape)
    else:
        seeds = np.asarray(seed_points_m, dtype=float)
        if seeds.ndim == 2 and seeds.shape[1] == 3:
            seeds = np.broadcast_to(onto_region(region, seeds)[0], (n,) + seeds.shape)
        elif seeds.ndim == 3 and seeds.shape[0] == n and seeds.shape[2] == 3:
            seeds = onto_region(region, seeds.reshape(-1, 3))[0].reshape(seeds.shape)
        else:
            raise ConfigError(f"seed_points_m: expected (K, 3) or ({n}, K, 3) positions, got shape {seeds.shape}")
    closest, _ = project_admissible(region, problem.uav_m)
    return np.concatenate([seeds, closest[:, None, :]], axis=1)


def static_seeds(problem: Problem, seed_points_m) -> np.ndarray:
    """The admissible seeds of the static search, (K', 3): the given (K, 3) or the default ones, those
    admissible within the region's tolerance, projected onto the region (:func:`onto_region`)."""
    if seed_points_m is None:
        seeds = default_seeds(problem.region, problem.settings)
    else:
        seeds = np.asarray(seed_points_m, dtype=float)
        if seeds.ndim != 2 or seeds.shape[1] != 3:
            raise ConfigError(f"seed_points_m: expected (K, 3) positions, got shape {seeds.shape}")
    points, ok = onto_region(problem.region, seeds)
    return points[ok]
