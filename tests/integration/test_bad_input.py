"""Bad input is rejected before any work, naming the field, the value and the allowed range;
nothing is written; the command exits non-zero without a traceback."""

import pytest

from irs_lib.cli import main
from tests.conftest import PARAMS

CASES = [
    ("radio.bandwith_hz=1e6", "radio.bandwith_hz: unknown parameter"),                  # misspelt key
    ("radio.p_avg_w=1.0", "radio.p_avg_w: unknown parameter"),                          # wrong unit
    ("radio.p_avg_dbm=-70", "greater than or equal to -60"),                             # out of range
    ("radio.jammer_power_dbm=abc", "radio.jammer_power_dbm"),                            # non-numeric
    ("scenario.jammer_radius_m=-5", "scenario.jammer_radius_m: Input should be greater than or equal to 0"),
    ("radio.wavelength_m=0", "radio.wavelength_m: Input should be greater than 0"),
    ("mobility.dt_s=0", "mobility.dt_s: Input should be greater than 0"),
    ("radio.bandwidth_hz=-1", "radio.bandwidth_hz: Input should be greater than 0"),
    ("radio.p_max_dbm=25", "p_max_dbm = 25.0 is below p_avg_dbm = 30.0"),
    ("scenario.irs.n_elements=5", "L must equal Lx * Lz"),
    ("mobility.flight_time_s=3", "q_end_m is unreachable"),
    ("scenario.jammer_radius_m=100.5", "S-procedure"),
    ("design.jammer_samples=0", "design.jammer_samples: Input should be greater than or equal to 1"),
    ("design.scheme=best", "design.scheme"),
    ("design.scheme=no_irs", "scenario.irs must be null"),
    ("design.p2_method=magic", "design.p2_method"),
    ("mobility.flight_time_s=10.25", "must be a positive integer"),
    ("scenario.q_start_m=[0, 0]", "scenario.q_start_m"),
    ("evaluation.jammer_irs_min_distance_m=75", "centre must be admissible"),
    ("design.mu1=0", "design.mu1"),
    ("scenario.uav_height_m=nan", "scenario.uav_height_m"),
]


@pytest.mark.parametrize("override, message", CASES)
def test_solve_rejects_bad_parameters(tmp_path, capsys, override, message):
    out = tmp_path / "out"
    code = main(["solve", str(PARAMS / "smoke.yaml"), "--set", override, "--out", str(out), "--no-rrd", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err, err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("override, message", [
    ("sweep.jammer_power_dbm=[]", "sweep axis sweep.jammer_power_dbm is empty"),
    ("sweep.jammer_radius_m=[20, 20]", "duplicate value 20.0"),
    ("sweep.schemes=[proposed@irs_x]", "deployment 'irs_x'"),
])
def test_sweep_rejects_bad_axes(tmp_path, capsys, override, message):
    out = tmp_path / "pts"
    code = main(["sweep", str(PARAMS / "fig3.yaml"), "--set", override, "--out", str(out),
                 "--summary", str(tmp_path / "s.csv")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and not out.exists() and not (tmp_path / "s.csv").exists()


def test_yaml_is_loaded_safely(tmp_path, capsys):
    evil = tmp_path / "evil.yaml"
    evil.write_text("extends: " + str(PARAMS / "smoke.yaml")
                    + "\nname: !!python/object/apply:os.system ['echo pwned']\n")
    code = main(["solve", str(evil), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "not valid YAML" in err and not (tmp_path / "o").exists()


def test_missing_file_and_bad_override_syntax(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["solve", str(PARAMS / "smoke.yaml"), "--set", "novalue", "--out", str(tmp_path / "o")]) == 2
    assert "expected key.path=value" in capsys.readouterr().err
