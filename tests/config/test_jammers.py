"""scenario.jammers: the schema's checks and messages, the resolved system, and config.json round trips."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError
from irs_lib.model.system import System

FIRST = "{center_m: [250.0, 50.0, 0.0], radius_m: 20.0, power_dbm: 30.0}"
SECOND = "{center_m: [120.0, 160.0, 0.0], radius_m: 15.0, power_dbm: 27.0}"


def smoke(*overrides):
    return load_params("params/smoke.yaml", list(overrides))


def test_one_jammer_by_the_list_is_the_system_of_the_single_keys():
    a, b = resolve(smoke()), resolve(smoke(f"scenario.jammers=[{FIRST}]"))
    assert a.resolved_dict() == b.resolved_dict()
    assert "other_jammers" not in a.resolved_dict() and a.n_jammers == 1 and a.other_jammers == ()


def test_two_jammers_resolve_and_round_trip():
    s = resolve(smoke(f"scenario.jammers=[{FIRST}, {SECOND}]"))
    assert s.n_jammers == 2
    assert s.other_jammers[0][:4] == (120.0, 160.0, 0.0, 15.0)
    assert s.other_jammers[0][4] == pytest.approx(10 ** (27.0 / 10) / 1000)
    assert s.strongest_jammer == 0
    views = s.jammer_views()
    assert [v.n_jammers for v in views] == [1, 1]
    assert np.array_equal(views[1].jammer_center_m, [120.0, 160.0, 0.0]) and views[1].jammer_radius_m == 15.0
    back = System.from_resolved_dict(s.resolved_dict())
    assert back.other_jammers == s.other_jammers
    nr = s.with_jammer(jammer_radius_m=0.0)                    # the non-robust design: every jammer known
    assert nr.jammer_radius_m == 0.0 and nr.other_jammers[0][3] == 0.0


def test_strongest_jammer_is_the_highest_power():
    louder = "{center_m: [120.0, 160.0, 0.0], radius_m: 15.0, power_dbm: 33.0}"
    assert resolve(smoke(f"scenario.jammers=[{FIRST}, {louder}]")).strongest_jammer == 1


@pytest.mark.parametrize("entry, words", [
    ("{center_m: [1, 2, 0], radius_m: 5, power_dbm: 81}", ["scenario.jammers.1.power_dbm", "less than or equal to 80"]),
    ("{center_m: [1, 2, 0], radius_m: -1, power_dbm: 20}", ["scenario.jammers.1.radius_m",
                                                            "greater than or equal to 0"]),
    ("{center_m: [1, 2], radius_m: 5, power_dbm: 20}", ["scenario.jammers.1.center_m"]),
    ("{center_m: [1, 2, 0], radius_m: 5}", ["scenario.jammers.1.power_dbm", "Field required"]),
    ("{center_m: [1, 2, 0], radius_m: 5, power_dbm: 20, height: 3}", ["scenario.jammers.1.height",
                                                                        "unknown parameter"]),
    ("{center_m: [1, 2, 90], radius_m: 15, power_dbm: 20}", ["scenario.jammers[1].radius_m", "uav_height_m"]),
])
def test_schema_names_the_field_and_the_range(entry, words):
    with pytest.raises(ConfigError) as err:
        smoke(f"scenario.jammers=[{FIRST}, {entry}]")
    for w in words:
        assert w in str(err.value)


def test_conflicting_single_keys_are_a_one_line_error():
    with pytest.raises(ConfigError) as err:
        smoke(f"scenario.jammers=[{SECOND}, {FIRST}]")
    lines = [ln for ln in str(err.value).splitlines() if "scenario.jammers[0]" in ln]
    assert len(lines) == 1 and "conflicts with scenario.jammer_center_m" in lines[0]
    with pytest.raises(ConfigError, match="conflicts"):
        smoke(f"scenario.jammers=[{FIRST}]", "radio.jammer_power_dbm=20")


def test_empty_or_too_many_jammers():
    with pytest.raises(ConfigError, match="scenario.jammers"):
        smoke("scenario.jammers=[]")
    with pytest.raises(ConfigError, match="scenario.jammers"):
        smoke("scenario.jammers=[" + ", ".join([FIRST] + [SECOND] * 8) + "]")


def test_exclusion_radius_applies_to_each_jammer():
    near = "{center_m: [201.5, 100.0, 5.0], radius_m: 10.0, power_dbm: 20.0}"     # 0.5 m from IRS-G
    with pytest.raises(ConfigError, match=r"scenario.jammers\[1\]'s nominal centre"):
        smoke(f"scenario.jammers=[{FIRST}, {near}]")


def test_maxmin_is_refused_with_several_jammers():
    with pytest.raises(ConfigError, match="maxmin"):
        smoke(f"scenario.jammers=[{FIRST}, {SECOND}]", "design.p2_method=maxmin")


def test_irs_m_generalises_to_the_irs_near_a_chosen_jammer():
    from irs_lib.pipeline.sweeps import sweep_points
    louder = "{center_m: [120.0, 160.0, 0.0], radius_m: 15.0, power_dbm: 33.0}"
    jam = f"scenario.jammers=[{FIRST}, {louder}]"
    for spec, want in (("near_jammer", [121.0, 160.0, 5.0]), ("near_jammer:0", [251.0, 50.0, 5.0])):
        params = load_params("params/fig2.yaml", [f"sweep.deployments.irs_m={spec}", jam])
        got = [pt.params["scenario"]["irs"]["position_m"] for pt in sweep_points(params)
               if pt.label == "proposed@irs_m"]
        assert all(g == want for g in got) and got
    with pytest.raises(ConfigError, match="out of range"):
        load_params("params/fig2.yaml", ["sweep.deployments.irs_m=near_jammer:2", jam])
    with pytest.raises(ConfigError, match="sweep.deployments.irs_m"):
        load_params("params/fig2.yaml", ["sweep.deployments.irs_m=nearby"])
