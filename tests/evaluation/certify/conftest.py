"""The small brute-force cases, built once for the searches' tests."""

import pytest

from tests.evaluation.certify.cases import MODEL_CASES, model_case


@pytest.fixture(scope="session")
def small_case():
    """See :func:`tests.evaluation.certify.cases.small_case` (far field, the paper's convention)."""
    return model_case(("far_field", "paper"))


@pytest.fixture(scope="session", params=list(MODEL_CASES), ids=lambda k: "-".join(k))
def any_model_case(request):
    """((channel model, convention), the small case under them), for every model and convention."""
    return request.param, model_case(request.param)
