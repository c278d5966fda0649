"""top_k_stable equals the first k columns of a stable argsort of the negated rows, ties and NaNs included."""

import numpy as np
import pytest

from irs_lib.core.selection import top_k_stable


def _reference(values, k):
    return np.argsort(-values, axis=1, kind="stable")[:, :k]


@pytest.mark.parametrize("k", [1, 2, 4, 9, 30, 40])
def test_equals_the_stable_sort_on_continuous_values(k):
    values = np.random.default_rng(k).standard_normal((50, 30))
    assert np.array_equal(top_k_stable(values, k), _reference(values, k))


@pytest.mark.parametrize("k", [1, 3, 5])
def test_ties_go_to_the_lower_index(k):
    """Few distinct values: most rows tie at their k-th value (the partition's pick is arbitrary there)."""
    values = np.random.default_rng(7).integers(0, 4, size=(200, 12)).astype(float)
    values[0] = 1.0                                    # a row of one value: the first k columns
    values[1, [2, 5]] = [-0.0, 0.0]
    assert np.array_equal(top_k_stable(values, k), _reference(values, k))
    assert np.array_equal(top_k_stable(values, k)[0], np.arange(k))


def test_nans_infinities_and_shapes():
    rng = np.random.default_rng(3)
    values = rng.standard_normal((40, 10))
    values[rng.random(values.shape) < 0.2] = np.nan
    values[3, 4], values[5, 1] = np.inf, -np.inf
    for k in (1, 3, 10):
        assert np.array_equal(top_k_stable(values, k), _reference(values, k))
    assert top_k_stable(np.zeros((0, 5)), 2).shape == (0, 2)
    assert top_k_stable(values, 99).shape == (40, 10)


@pytest.mark.parametrize("bad, match", [(dict(values=np.zeros(3), k=1), "values"), (dict(values=np.zeros((2, 2)), k=0),
                                                                                    "k")])
def test_bad_input_names_the_argument(bad, match):
    with pytest.raises(ValueError, match=match):
        top_k_stable(**bad)
