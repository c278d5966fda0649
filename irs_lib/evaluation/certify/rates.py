"""The slot rates as a function of the jamming gain, with the derivatives the static bound uses
(docs/certified_worst_case.md, section 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.model.rate import slot_rates_bps_hz


@dataclass(frozen=True)
class SlotRates:
    """r_n(g) = log2(1 + S_n / (p_m g + sigma^2)), S_n = p[n] g0[n]; arrays (N,), powers in watts.

    noise_w: sigma^2 (a float), or (N,) per slot: sigma^2 plus a background interference (one jammer's search
    among several, docs/certified_worst_case.md, "Several jammers")."""

    signal_w: np.ndarray          # p[n] g0[n]
    jammer_power_w: float
    noise_w: float | np.ndarray

    def _noise(self, slot):
        return self.noise_w if np.ndim(self.noise_w) == 0 else self.noise_w[slot]

    def rate(self, slot, gain) -> np.ndarray:
        """r_slot(gain), bit/s/Hz; slot (P,) int, gain (P,) linear."""
        return slot_rates_bps_hz(self.signal_w[slot], 1.0, gain, self.jammer_power_w, self._noise(slot))

    def derivatives(self, slot, gain):
        """(dr/dg, d^2r/dg^2) at the given gains; |dr/dg| and d^2r/dg^2 decrease in g >= 0."""
        s, pm = self.signal_w[slot], self.jammer_power_w
        y = pm * np.asarray(gain) + self._noise(slot)
        ln2 = np.log(2.0)
        return pm / ln2 * (1.0 / (y + s) - 1.0 / y), pm**2 / ln2 * (1.0 / y**2 - 1.0 / (y + s) ** 2)

    def gain_at_rate(self, slot, rate_bps_hz) -> np.ndarray:
        """The jamming gain at which slot's rate equals rate_bps_hz (inf where the rate is <= 0 or no jammer)."""
        rate_bps_hz = np.asarray(rate_bps_hz, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (self.signal_w[slot] / np.expm1(rate_bps_hz * np.log(2.0)) - self._noise(slot)) / self.jammer_power_w
        return np.where((rate_bps_hz > 0.0) & (self.jammer_power_w > 0.0), g, np.inf)
