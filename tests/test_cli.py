import json
import subprocess
import sys

import numpy as np

from irs_lib.io.atomic import write_npz
from tests.conftest import PARAMS


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "irs_lib", *args], capture_output=True, text=True, cwd=cwd)


def test_baseline_evaluate_check(tmp_path):
    out = tmp_path / "bl"
    r = _run("baseline", str(PARAMS / "smoke.yaml"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    printed = json.loads(r.stdout)
    assert printed == json.loads((out / "metrics.json").read_text())
    r = _run("evaluate", str(out))
    assert r.returncode == 0 and json.loads(r.stdout)["rate_nominal_bps_hz"] == printed["rate_nominal_bps_hz"]
    r = _run("check", str(out))
    assert r.returncode == 0 and "all constraints hold" in r.stdout
    # break the power constraint: check exits non-zero naming it
    with np.load(out / "solution.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["p"] = arrays["p"] * 2
    write_npz(out / "solution.npz", arrays)
    r = _run("check", str(out))
    assert r.returncode == 1 and "p_max" in r.stdout and "mean p" in r.stdout


def test_bad_parameter_exits_2_without_traceback_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    r = _run("baseline", str(PARAMS / "smoke.yaml"), "--set", "scenario.jammer_radius_m=-3", "--out", str(out))
    assert r.returncode == 2
    assert "scenario.jammer_radius_m" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_evaluate_with_a_tolerance_and_worst_of_one_slot(tmp_path):
    out = tmp_path / "bl"
    assert _run("baseline", str(PARAMS / "smoke.yaml"), "--out", str(out)).returncode == 0
    fine = json.loads(_run("evaluate", str(out), "--tolerance", "1e-5").stdout)
    assert fine["certify_tolerance_bps_hz"] == 1e-5 and fine["per_slot_bracket_width_bps_hz"] <= 1e-5 + 1e-12
    coarse = json.loads((out / "metrics.json").read_text())
    # the finer bracket lies inside the coarser one
    assert coarse["rate_per_slot_worst_lower_bound_bps_hz"] - 1e-12 <= fine["rate_per_slot_worst_lower_bound_bps_hz"]
    assert fine["rate_per_slot_worst_bps_hz"] <= coarse["rate_per_slot_worst_bps_hz"] + 1e-12
    r = _run("worst", str(out), "--slot", "4")
    assert r.returncode == 0, r.stderr
    w = json.loads(r.stdout)
    assert w["slot"] == 4 and w["converged"] and 0 <= w["bracket_bps_hz"] <= w["tolerance_bps_hz"]
    assert w["rate_lower_bound_bps_hz"] <= w["rate_worst_bps_hz"]
    r = _run("worst", str(out), "--slot", "20")
    assert r.returncode == 2 and "--slot 20" in r.stderr and "Traceback" not in r.stderr
    r = _run("evaluate", str(out), "--tolerance", "0")
    assert r.returncode == 2 and "(0, 1]" in r.stderr
