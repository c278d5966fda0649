import json

import numpy as np
import pytest

from irs_lib.core.errors import SolutionError
from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io.solution import load_solution, save_solution
from irs_lib.model.solution import Solution
from tests.conftest import system_for


def test_round_trip_gives_the_same_numbers(tmp_path):
    params, s = system_for("smoke.yaml")
    sol = baseline_solution(s)
    m = evaluate(sol, s, params.evaluation).metrics()
    save_solution(tmp_path / "run", sol, params, s, m)
    sol2, params2, s2 = load_solution(tmp_path / "run")
    for a, b in zip(sol.arrays().values(), sol2.arrays().values()):
        assert np.array_equal(a, b) and b.dtype == np.float64
    assert params2 == params and s2.resolved_dict() == s.resolved_dict()
    assert evaluate(sol2, s2, params2.evaluation).metrics() == m
    assert (json.loads((tmp_path / "run" / "metrics.json").read_text())["rate_nominal_bps_hz"]
            == m["rate_nominal_bps_hz"])
    cfg = json.loads((tmp_path / "run" / "config.json").read_text())
    assert set(cfg) == {"params", "resolved"} and cfg["resolved"]["n_slots"] == s.n_slots


def test_same_solution_same_bytes(tmp_path):
    params, s = system_for("smoke.yaml")
    sol = baseline_solution(s)
    for d in ("a", "b"):
        save_solution(tmp_path / d, sol, params, s, evaluate(sol, s, params.evaluation).metrics())
    for f in ("solution.npz", "config.json", "metrics.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    assert not list(tmp_path.glob("*/.*.tmp"))


def test_wrong_shapes_are_rejected(tmp_path):
    params, s = system_for("smoke.yaml")
    sol = baseline_solution(s)
    with pytest.raises(SolutionError, match="theta"):
        Solution(sol.q_m, sol.p_w, sol.theta[:, :1]).validate(s)
    with pytest.raises(SolutionError, match="float64"):
        Solution(sol.q_m.astype(np.float32), sol.p_w, sol.theta).validate(s)
    with pytest.raises(SolutionError, match="missing"):
        load_solution(tmp_path)
