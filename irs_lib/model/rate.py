"""The achievable rate, eq. (R0)."""

from __future__ import annotations

import numpy as np


def slot_rates_bps_hz(p_w, signal_gain, jamming_gain, jammer_power_w: float, noise_w: float) -> np.ndarray:
    """log2(1 + p[n] g0[n] / (p_m g_m[n] + sigma^2)) per slot (broadcasting), bit/s/Hz.

    p_w and signal_gain broadcast against jamming_gain: e.g. p (N,), g0 (N,), g_m (N, M) with the
    jammer axis last needs p[:, None], g0[:, None].
    """
    sinr = np.asarray(p_w) * np.asarray(signal_gain) / (jammer_power_w * np.asarray(jamming_gain) + noise_w)
    return np.log2(1.0 + sinr)


def average_rate_bps_hz(slot_rates: np.ndarray, axis: int = 0) -> np.ndarray:
    """(1/N) sum_n of the slot rates along the slot axis (eq. R0)."""
    return np.mean(slot_rates, axis=axis)
