"""The memory limit a run may be given (``--max-memory-gb``, ``run_sweep(max_memory_gb=...)``), validated before any
work; what the limit does is :func:`irs_lib.pipeline.resources.memory_limit`. Standard library only: the command
line checks its arguments with it before it loads the design code."""

from __future__ import annotations

import math

from irs_lib.core.errors import ConfigError


def check_memory_limit(gb: float | None, field: str = "--max-memory-gb") -> float | None:
    """A memory limit as given (GiB, > 0) or None; anything else is a ConfigError naming the field."""
    if gb is None:
        return None
    if not (isinstance(gb, (int, float)) and math.isfinite(gb) and gb > 0):
        raise ConfigError(f"{field}: {gb!r} is not a positive number of GB")
    return float(gb)
