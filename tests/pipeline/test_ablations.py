"""Channel-model ablation of a saved design read from its point directory."""

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.channel_models import COMPARED_RATES
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io.solution import save_solution
from irs_lib.pipeline.ablations import channel_model_table, channel_model_tables
from tests.conftest import IRS_M, system_for


def test_table_of_a_point_directory(tmp_path):
    params, s = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=0")
    sol = baseline_solution(s)
    save_solution(tmp_path / "pt", sol, params, s)
    t = channel_model_table(tmp_path / "pt")
    assert list(t["rate"]) == list(COMPARED_RATES) and set(t["point"]) == {"pt"}
    assert {"far_field", "spherical", "spherical_relative_difference", "spherical_differs"} <= set(t.columns)
    # the far-field column is the evaluator's own number for that design
    assert t.loc[t.rate == "rate_nominal_bps_hz", "far_field"].iloc[0] == evaluate(sol, s, params.evaluation).rate_nominal_bps_hz
    assert len(channel_model_tables([tmp_path / "pt", tmp_path / "pt"])) == 2 * len(COMPARED_RATES)
