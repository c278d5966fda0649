"""The achievable rate, eq. (R0), and the SINR it is made of: the one implementation every caller uses.

R0 of slot n is log2(1 + SINR[n]) with SINR[n] = p[n] g0[n] / (p_m g_m[n] + sigma^2) (eq. 9-10 give g0
and g_m). The P1 gain per watt g0 / (p_m g_m + sigma^2) is :func:`sinr_per_w`; every solver that
scores a rate, the evaluator and the power allocation go through :func:`rate_from_sinr_bps_hz`.

Derivations: docs/model.md.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.units import linear_to_db

LN2 = float(np.log(2.0))


def rate_from_sinr_bps_hz(sinr) -> np.ndarray:
    """log2(1 + SINR) in bit/s/Hz (elementwise, accurate for small SINR: log1p)."""
    return np.log1p(np.asarray(sinr, dtype=float)) / LN2


def sinr_from_rate(rate_bps_hz) -> np.ndarray:
    """The inverse, 2^R - 1 (elementwise)."""
    return np.expm1(np.asarray(rate_bps_hz, dtype=float) * LN2)


def sinr_gap_db(rate_high_bps_hz, rate_low_bps_hz) -> np.ndarray:
    """How far rate_low is below rate_high, as the SINR ratio in dB (e.g. a design against its SDR bound)."""
    return linear_to_db(sinr_from_rate(rate_high_bps_hz) / np.maximum(sinr_from_rate(rate_low_bps_hz), 1e-300))


def sinr_per_w(signal_gain, jamming_gain, jammer_power_w: float, noise_w: float) -> np.ndarray:
    """g0 / (p_m g_m + sigma^2): the SINR per watt of transmit power (the P1 gain), broadcasting, 1/W."""
    return np.asarray(signal_gain) / (jammer_power_w * np.asarray(jamming_gain) + noise_w)


def slot_rates_bps_hz(p_w, signal_gain, jamming_gain, jammer_power_w: float, noise_w: float) -> np.ndarray:
    """R0 per slot, log2(1 + p[n] g0[n] / (p_m g_m[n] + sigma^2)) (broadcasting), bit/s/Hz.

    p_w and signal_gain broadcast against jamming_gain: e.g. p (N,), g0 (N,), g_m (N, M) with the
    jammer axis last needs p[:, None], g0[:, None].
    """
    return rate_from_sinr_bps_hz(np.asarray(p_w) * sinr_per_w(signal_gain, jamming_gain, jammer_power_w, noise_w))


def average_rate_bps_hz(slot_rates: np.ndarray, axis: int = 0) -> np.ndarray:
    """(1/N) sum_n of the slot rates along the slot axis (eq. R0)."""
    return np.mean(slot_rates, axis=axis)
