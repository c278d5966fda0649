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
