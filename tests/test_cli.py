import importlib
import ipaddress
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import irs_lib.cli as cli
from irs_lib.cli import view
from irs_lib.io.atomic import write_npz
from tests.conftest import PARAMS


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "irs_lib", *args], capture_output=True, text=True, cwd=cwd)


@pytest.mark.slow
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


@pytest.mark.slow
def test_bad_parameter_exits_2_without_traceback_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    r = _run("baseline", str(PARAMS / "smoke.yaml"), "--set", "scenario.jammer_radius_m=-3", "--out", str(out))
    assert r.returncode == 2
    assert "scenario.jammer_radius_m" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_evaluate_with_a_tolerance_and_worst_of_one_slot(tmp_path):
    out = tmp_path / "bl"
    assert _run("baseline", str(PARAMS / "smoke.yaml"), "--out", str(out)).returncode == 0
    fine = json.loads(_run("evaluate", str(out), "--tolerance", "1e-4").stdout)
    assert fine["certify_tolerance_bps_hz"] == 1e-4 and fine["per_slot_bracket_width_bps_hz"] <= 1e-4 + 1e-12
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
    assert cli.main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.rrd" in err and "Traceback" not in err
    r = _run("view", str(tmp_path / "missing"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "run.rrd" in r.stderr


def test_view_command_lines(tmp_path, monkeypatch, capsys):
    """The viewer is this environment's rerun on DIR/run.rrd, listening on 127.0.0.1 unless --bind says otherwise;
    --web serves it (flags the installed rerun has) and prints the URL."""
    (tmp_path / "run.rrd").write_bytes(b"")
    rerun = str(Path(sys.executable).parent / "rerun")
    assert view.viewer_argv(tmp_path) == [rerun, str(tmp_path / "run.rrd"), "--bind", "127.0.0.1"]
    web = view.viewer_argv(tmp_path, web=True, web_port=9100, grpc_port=9200)
    assert web == [rerun, str(tmp_path / "run.rrd"), "--bind", "127.0.0.1", "--serve-web", "--web-viewer-port", "9100",
                   "--port", "9200"]
    assert view.viewer_argv(tmp_path, bind="0.0.0.0")[2:4] == ["--bind", "0.0.0.0"]
    help_text = subprocess.run([rerun, "--help"], capture_output=True, text=True).stdout
    assert all(flag in help_text for flag in ("--serve-web", "--web-viewer-port", "--port", "--bind"))
    assert view.web_viewer_url(9100, 9200) == "http://localhost:9100/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A9200%2Fproxy"
    # the command runs exactly that command line (here recorded instead of launched)
    launched = []
    monkeypatch.setattr(view.subprocess, "run",
                        lambda argv: launched.append(argv) or subprocess.CompletedProcess(argv, 0))
    assert cli.main(["view", str(tmp_path), "--web", "--web-port", "9100", "--grpc-port", "9200"]) == 0
    assert launched == [web]
    assert view.web_viewer_url(9100, 9200, "127.0.0.1") in capsys.readouterr().out
    assert cli.main(["view", str(tmp_path)]) == 0 and launched[-1] == view.viewer_argv(tmp_path)
    assert cli.main(["view", str(tmp_path), "--bind", "0.0.0.0"]) == 0
    assert launched[-1] == view.viewer_argv(tmp_path, bind="0.0.0.0")


def test_channel_models_without_results_exits_2_naming_the_file(tmp_path):
    out = tmp_path / "cm.csv"
    r = _run("channel-models", "--results", str(tmp_path / "results"), "--sweeps", "fig2", "--out", str(out))
    assert r.returncode == 2 and "fig2.csv" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def _listening(port: int) -> set[str]:
    """The local addresses of the sockets listening on ``port`` (/proc/net/tcp and tcp6, state 0A)."""
    out = set()
    for table, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                raw = bytes.fromhex(address)
                words = [raw[i:i + 4][::-1] for i in range(0, len(raw), 4)]      # each 32-bit word little-endian
                out.add(ipaddress.ip_address(b"".join(words)).compressed if v6 else
                        ipaddress.ip_address(raw[::-1]).compressed)
    return out


def test_the_web_viewer_listens_on_loopback_only(tmp_path):
    """``view --web`` with the defaults: rerun's web viewer and gRPC server listen on 127.0.0.1, nowhere else."""
    assert _run("solve", str(PARAMS / "smoke.yaml"), "--out", str(tmp_path), "--quiet").returncode == 0
    ports = []
    for _ in range(2):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            ports.append(s.getsockname()[1])
    proc = subprocess.Popen([sys.executable, "-m", "irs_lib", "view", str(tmp_path), "--web", "--web-port",
                             str(ports[0]), "--grpc-port", str(ports[1])], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(_listening(p) for p in ports):
            assert proc.poll() is None, "the viewer exited"
            time.sleep(0.2)
        assert [_listening(p) for p in ports] == [{"127.0.0.1"}, {"127.0.0.1"}]
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert f"http://127.0.0.1:{ports[0]}/" in proc.stdout.read()


@pytest.mark.slow
def test_solve_past_its_memory_limit_exits_2_naming_the_run_and_writes_nothing(tmp_path):
    """0.01 GB beyond a fresh process's own: the smoke design needs 30 to 50 MB more (measured)."""
    out = tmp_path / "capped"
    r = _run("solve", str(PARAMS / "smoke.yaml"), "--out", str(out), "--quiet", "--max-memory-gb", "0.01")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1
    assert r.stderr.startswith("error: smoke: needs more memory than --max-memory-gb 0.01"), r.stderr
    assert not out.exists()
    r = _run("solve", str(PARAMS / "smoke.yaml"), "--out", str(out), "--quiet", "--max-memory-gb", "0")
    assert r.returncode == 2 and "--max-memory-gb" in r.stderr and "positive" in r.stderr
    # with a viewer address too: refused before the viewer is asked or run.rrd's temporary file opened
    r = _run("solve", str(PARAMS / "smoke.yaml"), "--out", str(out), "--quiet", "--max-memory-gb", "1",
             "--connect", "rerun+http://127.0.0.1:9/proxy")
    assert r.returncode == 2 and "--max-memory-gb" in r.stderr and "streaming" not in r.stderr, r.stderr
    assert not out.exists()


def test_every_command_has_its_module_and_the_light_ones_load_no_solver_or_viewer():
    """The parser's commands are the table's, each module runs one; evaluate, worst, check and report load
    neither cvxpy nor rerun (read from the import graph: the closure of each command's module)."""
    from tests.helpers.imports import all_imports, closure, import_graph

    assert set(cli.build_parser()._subparsers._group_actions[0].choices) == set(cli.COMMANDS)
    assert all(callable(importlib.import_module(m).run) for m in cli.COMMANDS.values())
    graph, _ = import_graph(commands=False)
    names = all_imports()
    for command in ("evaluate", "worst", "check", "report", "channel-models"):
        loaded = {n.split(".")[0] for m in closure(graph, ["irs_lib.__main__", cli.COMMANDS[command]])
                  for n in names.get(m, ())}
        assert not loaded & {"cvxpy", "rerun"}, (command, loaded & {"cvxpy", "rerun"})
    sweep = {n.split(".")[0] for m in closure(graph, ["irs_lib.__main__", cli.COMMANDS["sweep"]]) for n in names[m]}
    assert "cvxpy" in sweep        # the check sees a heavy import where there is one
