"""Every run records the far-field validity indicators of its links, and ``solve`` warns in one line when
a far-field design has a link inside the array's Fraunhofer distance."""

import json

import numpy as np

from irs_lib.cli import main
from tests.conftest import PARAMS


def _solve(tmp_path, capsys, *overrides):
    sets = [x for o in overrides for x in ("--set", o)]
    assert main(["solve", str(PARAMS / "smoke.yaml"), "--out", str(tmp_path), "--quiet", "--no-rrd", *sets]) == 0
    return json.loads((tmp_path / "metrics.json").read_text()), capsys.readouterr().err


def test_a_far_field_design_in_the_near_field_warns_once(tmp_path, capsys):
    """IRS-G (the smoke profile's 2 x 2 array, d_F = 2 D^2 / lambda = 0.40 m) with the GN 5.10 m away:
    outside d_F for 2 x 2, so no warning; a 10 x 10 array (d_F = 32.2 m) puts the GN inside."""
    m, err = _solve(tmp_path / "small", capsys)
    v = m["far_field_validity"]
    assert not v["links"]["gn_irs"]["inside_fraunhofer"] and "warning" not in err
    assert np.isclose(v["fraunhofer_distance_m"], 2 * (np.sqrt(2) * 0.3974 / 2) ** 2 / 0.3974)
    m, err = _solve(tmp_path / "large", capsys, "scenario.irs.lx=10", "scenario.irs.lz=10",
                    "mobility.flight_time_s=8", "design.max_ao_iterations=1")
    v = m["far_field_validity"]
    assert v["links"]["gn_irs"]["inside_fraunhofer"] and not v["links"]["uav_irs_closest"]["inside_fraunhofer"]
    lines = [x for x in err.splitlines() if "warning" in x]
    assert len(lines) == 1 and "GN-IRS 5.10 m" in lines[0] and "32.2 m" in lines[0]
    # the same design problem on the exact channel: no warning, the indicators still recorded
    m, err = _solve(tmp_path / "exact", capsys, "scenario.irs.lx=10", "scenario.irs.lz=10",
                    "mobility.flight_time_s=8", "design.max_ao_iterations=1", "scenario.channel_model=exact")
    assert m["far_field_validity"]["links"]["gn_irs"]["inside_fraunhofer"] and "warning" not in err
