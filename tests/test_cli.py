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


def test_view_without_recording_exits_2_with_one_line(tmp_path, capsys):
    from irs_lib.cli import main

    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.rrd" in err and "Traceback" not in err
    r = _run("view", str(tmp_path / "missing"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "run.rrd" in r.stderr


def test_view_command_lines(tmp_path, monkeypatch, capsys):
    """The viewer is this environment's rerun on DIR/run.rrd; --web serves it (flags the installed rerun has) and prints the URL."""
    from pathlib import Path

    import irs_lib.cli as cli

    (tmp_path / "run.rrd").write_bytes(b"")
    rerun = str(Path(sys.executable).parent / "rerun")
    assert cli.viewer_argv(tmp_path) == [rerun, str(tmp_path / "run.rrd")]
    web = cli.viewer_argv(tmp_path, web=True, web_port=9100, grpc_port=9200)
    assert web == [rerun, str(tmp_path / "run.rrd"), "--serve-web", "--web-viewer-port", "9100", "--port", "9200"]
    help_text = subprocess.run([rerun, "--help"], capture_output=True, text=True).stdout
    assert all(flag in help_text for flag in ("--serve-web", "--web-viewer-port", "--port"))
    assert cli.web_viewer_url(9100, 9200) == "http://localhost:9100/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A9200%2Fproxy"
    # the command runs exactly that command line (here recorded instead of launched)
    launched = []
    monkeypatch.setattr(cli.subprocess, "run", lambda argv: launched.append(argv) or subprocess.CompletedProcess(argv, 0))
    assert cli.main(["view", str(tmp_path), "--web", "--web-port", "9100", "--grpc-port", "9200"]) == 0
    assert launched == [web]
    assert cli.web_viewer_url(9100, 9200) in capsys.readouterr().out
    assert cli.main(["view", str(tmp_path)]) == 0 and launched[-1] == cli.viewer_argv(tmp_path)


def test_channel_models_without_results_exits_2_naming_the_file(tmp_path):
    out = tmp_path / "cm.csv"
    r = _run("channel-models", "--results", str(tmp_path / "results"), "--sweeps", "fig2", "--out", str(out))
    assert r.returncode == 2 and "fig2.csv" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()
