import warnings

import numpy as np

from irs_lib.core import units


def test_dbm_round_trip_and_anchors():
    assert units.dbm_to_w(30.0) == 1.0
    assert np.isclose(units.dbm_to_w(31.76), 1.4997, rtol=1e-4)
    x = np.array([-169.0, -30.0, 0.0, 17.3])
    assert np.allclose(units.w_to_dbm(units.dbm_to_w(x)), x)
    assert np.allclose(units.linear_to_db(units.db_to_linear(x)), x)


def test_noise_power_of_one_megahertz():
    # -169 dBm/Hz over 1 MHz = -109 dBm
    assert np.isclose(units.w_to_dbm(units.noise_power_w(-169.0, 1e6)), -109.0)


def test_zero_power_is_minus_infinity_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert units.linear_to_db(0.0) == -np.inf
        assert units.w_to_dbm(0.0) == -np.inf
        assert np.array_equal(units.w_to_dbm(np.array([0.0, 1e-3])), [-np.inf, 0.0])
    assert units.db_to_linear(units.linear_to_db(0.0)) == 0.0
