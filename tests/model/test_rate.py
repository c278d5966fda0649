import numpy as np

from irs_lib.model.rate import average_rate_bps_hz, slot_rates_bps_hz


def test_rate_monotonicity_and_noise_limit(rng):
    p, g0, gm = rng.uniform(0.1, 1.5, 20), rng.uniform(1e-9, 1e-7, 20), rng.uniform(1e-9, 1e-7, 20)
    r = slot_rates_bps_hz(p, g0, gm, 1.0, 1e-14)
    assert np.all(slot_rates_bps_hz(p, g0, gm, 2.0, 1e-14) < r)      # more jamming power, lower rate
    assert np.all(slot_rates_bps_hz(1.1 * p, g0, gm, 1.0, 1e-14) > r)  # more transmit power, higher rate
    assert np.all(r >= 0)
    # noise-only limit
    assert np.allclose(slot_rates_bps_hz(p, g0, gm, 0.0, 1e-14), np.log2(1 + p * g0 / 1e-14))
    assert np.isclose(average_rate_bps_hz(r), r.mean())
