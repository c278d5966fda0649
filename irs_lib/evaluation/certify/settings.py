"""The certified evaluator's settings: the tolerance, the box budgets, the depth, the chunk size and
the default seeds, validated once (every bad value names its field)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.config.schema import EvaluationParams
from irs_lib.core.errors import ConfigError

CHUNK_ELEMENTS = 2**21           # complex entries of one chunk's gathered IRS weights (32 MiB)
SHARED_CHUNK_PAIRS = 2**15       # (box, slot) pairs bounded at once by a model that computes each box's rows once
DEFAULT_SEED_SAMPLES = 256       # default seed positions per sampler (volume, cap, base, exclusion sphere)
DEFAULT_SEED = 20240611          # generator seed of the default seed positions (the worst cases have no seed parameter)


@dataclass(frozen=True)
class CertifySettings:
    """How far and how long the branch and bound searches.

    tolerance_bps_hz: the bracket worst_rate - rate_lower_bound each search must reach (bit/s/Hz, > 0).
    max_boxes_per_slot: box budget of each slot's per-slot search; max_boxes_static: box budget of the
    static search; max_boxes_static_product: that of the static search over product boxes of K >= 2 jammers
    (:mod:`irs_lib.evaluation.certify.several`); max_depth: the deepest octant split. A search that exhausts
    a budget keeps its (valid) bracket and reports converged False.
    chunk_pairs: (slot, box) pairs bounded at once (None: CHUNK_ELEMENTS / L), which caps the memory.
    seed_samples, seed: the default seed positions, seed_samples per sampler (volume, cap, base,
    exclusion sphere) from ``numpy.random.default_rng(seed)``; they make the search deterministic.
    """

    tolerance_bps_hz: float = 1e-3
    max_boxes_per_slot: int = 500_000
    max_boxes_static: int = 500_000
    max_boxes_static_product: int = 20_000
    max_depth: int = 40
    chunk_pairs: int | None = None
    seed_samples: int = DEFAULT_SEED_SAMPLES
    seed: int = DEFAULT_SEED

    def __post_init__(self):
        tol = self.tolerance_bps_hz
        if not (np.isfinite(tol) and tol > 0.0):
            raise ConfigError(f"tolerance_bps_hz: must be finite and > 0, got {tol}")
        for name, low in (("max_boxes_per_slot", 1), ("max_boxes_static", 1), ("max_boxes_static_product", 1),
                          ("max_depth", 1),
                          ("seed_samples", 1), ("seed", 0)):
            value = getattr(self, name)
            if int(value) != value or value < low:
                raise ConfigError(f"{name}: must be an integer >= {low}, got {value}")
        chunk = self.chunk_pairs
        if chunk is not None and (int(chunk) != chunk or chunk < 8):
            raise ConfigError(f"chunk_pairs: must be an integer >= 8 or None, got {chunk}")

    @classmethod
    def from_params(cls, evaluation: EvaluationParams, tolerance_bps_hz: float | None = None) -> "CertifySettings":
        """The settings of ``params.evaluation`` (certify_tolerance_bps_hz, certify_max_boxes_per_slot,
        certify_max_boxes_static, certify_max_boxes_static_product); tolerance_bps_hz, if given, replaces the
        file's tolerance."""
        tol = evaluation.certify_tolerance_bps_hz if tolerance_bps_hz is None else float(tolerance_bps_hz)
        return cls(tolerance_bps_hz=tol, max_boxes_per_slot=evaluation.certify_max_boxes_per_slot,
                   max_boxes_static=evaluation.certify_max_boxes_static,
                   max_boxes_static_product=evaluation.certify_max_boxes_static_product)

    def chunk_for(self, n_elements: int) -> int:
        """(slot, box) pairs per chunk for an array of n_elements: chunk_pairs, or CHUNK_ELEMENTS / L (>= 64)."""
        if self.chunk_pairs is not None:
            return int(self.chunk_pairs)
        return int(max(64, CHUNK_ELEMENTS // max(n_elements, 1)))
