"""Unit conversions: the one place where dB, dBm and watts meet."""

from __future__ import annotations

import numpy as np


def db_to_linear(x_db):
    """Power ratio in dB -> linear ratio."""
    return 10.0 ** (np.asarray(x_db, dtype=float) / 10.0)


def _log10_of_power(x) -> np.ndarray:
    """log10 of a non-negative power or power ratio; a zero maps to -inf (its defined dB value), silently."""
    with np.errstate(divide="ignore"):
        return np.log10(np.asarray(x, dtype=float))


def linear_to_db(x):
    """Linear power ratio -> dB; 0 -> -inf dB."""
    return 10.0 * _log10_of_power(x)


def dbm_to_w(x_dbm):
    """Power in dBm -> watts (0 dBm = 1 mW)."""
    return 10.0 ** ((np.asarray(x_dbm, dtype=float) - 30.0) / 10.0)


def w_to_dbm(x_w):
    """Power in watts -> dBm; 0 W -> -inf dBm."""
    return 10.0 * _log10_of_power(x_w) + 30.0


def noise_power_w(psd_dbm_per_hz: float, bandwidth_hz: float) -> float:
    """Thermal noise power in watts from a power spectral density (dBm/Hz) and a bandwidth (Hz)."""
    return float(dbm_to_w(psd_dbm_per_hz) * bandwidth_hz)
