"""The small brute-force case, built once for the searches' tests."""

import pytest

from tests.evaluation.certify.cases import small_case as _small_case


@pytest.fixture(scope="session")
def small_case():
    """See :func:`tests.evaluation.certify.cases.small_case`."""
    return _small_case()
