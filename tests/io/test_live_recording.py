"""A run streamed live to a rerun viewer: the entities arrive while Algorithm 2 runs, the saved run.rrd
(and what the viewer received) holds the same entities and values as a run recorded without streaming,
a viewer that goes away does not stop the run, and no viewer at the address stops it before any work;
where a Vulkan driver exists (a software one will do), a headless viewer paints the run as it goes.

The "viewer" is a gRPC server of the locked rerun-sdk (``rerun --serve-grpc --save FILE``, headless) on
127.0.0.1 and a free port, which writes everything it receives to FILE as it arrives.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import rerun_cli
from matplotlib.image import imread
from rerun.experimental import ViewerClient

from irs_lib.core.errors import IrsLibError
from irs_lib.design.schemes import run_scheme
from irs_lib.io.recording import spawn_viewer
from irs_lib.io.run import RECORDING_FILE
from irs_lib.io.viewer_address import viewer_listening
from tests.conftest import PARAMS, ROOT, system_for

RERUN_BINARY = Path(rerun_cli.__file__).parent / "rerun"     # the executable itself (.venv/bin/rerun wraps it)
# a smoke run long enough to watch: mu2 tiny, so Algorithm 2 goes on until rejected steps shrink the trust
# region below its minimum (about 27 iterations, a few seconds)
LONG_RUN = ["--set", "design.mu2=1e-9", "--set", "design.max_ao_iterations=40"]
STARTUP_S = 30.0


def _env() -> dict:
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "RERUN_ANALYTICS": "0",
            "PYTHONPATH": str(ROOT)}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def solve_argv(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "irs_lib", "solve", str(PARAMS / "smoke.yaml"), *LONG_RUN, "--quiet",
            "--out", str(out), *extra]


class GrpcServer:
    """``rerun --serve-grpc --bind 127.0.0.1 --port P --save FILE`` as a child process (stopped by stop())."""

    def __init__(self, save: Path):
        self.port, self.save = free_port(), save
        self.url = f"rerun+http://127.0.0.1:{self.port}/proxy"
        self.log = open(save.with_suffix(".log"), "w")
        self.proc = subprocess.Popen([str(RERUN_BINARY), "--serve-grpc", "--bind", "127.0.0.1", "--port",
                                      str(self.port), "--save", str(save)], stdout=self.log,
                                     stderr=subprocess.STDOUT, env=_env())
        deadline = time.monotonic() + STARTUP_S
        while not viewer_listening(self.url, timeout_s=0.5):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                pytest.fail(f"the rerun gRPC server did not start: {save.with_suffix('.log').read_text()[-2000:]}")
            time.sleep(0.1)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.log.close()


def entity_paths(path: Path) -> set[str]:
    """The entity paths in a (possibly still growing) .rrd file; empty while it cannot be read yet."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # the server's file has no footer until it closes
        try:
            return {str(c.entity_path) for c in rr.chunk.RrdReader(str(path)).stream().to_chunks()}
        except (RuntimeError, ValueError, OSError):
            return set()


def recording_rows(path: Path) -> tuple[list[str], dict[str, list[str]]]:
    """(recording ids, entity path -> its rows, each the sorted (column, value) pairs of one row, sorted):
    the content of a recording independent of how its rows were split into chunks and in which order they
    were sent (row ids and chunk ids left out)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = rr.chunk.RrdReader(str(path))
        stores = reader.recordings()
        rows: dict[str, list[str]] = {}
        for store in stores:
            for chunk in reader.stream(store=store).to_chunks():
                batch = chunk.to_record_batch()
                names = [n for n in batch.schema.names if not n.startswith("rerun.")]
                cols = {n: batch.column(n).to_pylist() for n in names}
                rows.setdefault(str(chunk.entity_path), []).extend(
                    repr(sorted((n, cols[n][i]) for n in names)) for i in range(batch.num_rows))
    return [s.recording_id for s in stores], {k: sorted(v) for k, v in rows.items()}


@pytest.fixture(scope="module")
def streamed(tmp_path_factory):
    """One streamed solve: what the server's file held when the first iteration arrived, whether the solver
    was still running then, and at the end the run directory, the server's file and the solver's stderr."""
    tmp = tmp_path_factory.mktemp("live")
    server = GrpcServer(tmp / "received.rrd")
    out = tmp / "run"
    try:
        proc = subprocess.Popen(solve_argv(out, "--connect", server.url), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=_env())
        try:
            first, running = set(), False
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline:
                alive = proc.poll() is None
                seen = entity_paths(server.save)
                if "/world/trajectory/accepted" in seen:
                    first, running = seen, alive
                    break
                if not alive:
                    break
                time.sleep(0.05)
            stdout, stderr = proc.communicate(timeout=300)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    finally:
        time.sleep(0.5)                             # let the server write what it last received
        server.stop()
    assert proc.returncode == 0, stderr[-3000:]
    return {"first": first, "running": running, "out": out, "received": server.save, "stderr": stderr}


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """The same solve without streaming: its run.rrd is what record_run writes."""
    out = tmp_path_factory.mktemp("plain") / "run"
    r = subprocess.run(solve_argv(out), capture_output=True, text=True, env=_env(), timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return out


@pytest.mark.slow
def test_iterations_arrive_while_the_solver_runs(streamed):
    """The first iteration's trajectory and rates reach the viewer while the solver process is still running,
    before the entities logged only at the end (the final and the per-iteration static trajectories, the
    ground grid, the UAV's flight)."""
    at_end = {"/world/trajectory/final", "/world/trajectory/iterations/00", "/world/scene/ground", "/world/uav"}
    first = streamed["first"]
    assert "/world/trajectory/accepted" in first and "/plots/rates/objective" in first, first
    assert streamed["running"]
    assert not first & at_end, first & at_end
    assert "/world/scene/gn" in first                   # the scene goes out at the start
    assert at_end <= entity_paths(streamed["received"])


@pytest.mark.slow
def test_saved_and_received_recordings_equal_one_without_streaming(streamed, plain):
    """run.rrd of the streamed run, and what the viewer received, hold the same recording (id, entities,
    rows and values) as run.rrd of the same run without streaming; so does rerun's own comparison of the
    compacted files. The design itself is unchanged (same solution files)."""
    ids, rows = recording_rows(plain / RECORDING_FILE)
    assert ids == ["smoke-proposed"] and "/world/trajectory/iterations/00" in rows and len(rows) > 40
    assert recording_rows(streamed["out"] / RECORDING_FILE) == (ids, rows)
    assert recording_rows(streamed["received"]) == (ids, rows)
    for name in ("solution.npz", "metrics.json", "history.csv"):
        assert (streamed["out"] / name).read_bytes() == (plain / name).read_bytes(), name
    optimized = []
    for f in (streamed["out"] / RECORDING_FILE, plain / RECORDING_FILE):
        target = f.parent / "optimized.rrd"
        with open(target, "wb") as fh:
            subprocess.run([str(RERUN_BINARY), "rrd", "optimize", str(f)], stdout=fh, stderr=subprocess.DEVNULL,
                           check=True, timeout=120)
        optimized.append(str(target))
    r = subprocess.run([str(RERUN_BINARY), "rrd", "compare", "--unordered", *optimized], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert not list(streamed["out"].glob(".*.tmp"))


@pytest.mark.slow
def test_a_viewer_that_goes_away_does_not_stop_the_run(tmp_path, plain):
    """The server stops as soon as the first iteration has reached it: the solver says so once, finishes,
    and its run.rrd still equals the recording of the run without streaming."""
    server = GrpcServer(tmp_path / "received.rrd")
    out = tmp_path / "run"
    proc = subprocess.Popen(solve_argv(out, "--connect", server.url), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    try:
        deadline = time.monotonic() + 300
        while "/world/trajectory/accepted" not in entity_paths(server.save):
            assert proc.poll() is None and time.monotonic() < deadline, "no iteration reached the server"
            time.sleep(0.05)
        server.stop()
        _, stderr = proc.communicate(timeout=300)
    finally:
        server.stop()
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 0, stderr[-3000:]
    assert stderr.count("stopped taking the stream") == 1, stderr[-3000:]
    assert recording_rows(out / RECORDING_FILE) == recording_rows(plain / RECORDING_FILE)


def test_no_viewer_at_the_address_stops_before_any_work(tmp_path):
    """Nothing listens at --connect's address: exit status 2, one line naming the address, nothing written."""
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"
    out = tmp_path / "run"
    r = subprocess.run(solve_argv(out, "--connect", url), capture_output=True, text=True, env=_env(), timeout=120)
    assert r.returncode == 2
    assert f"error: viewer {url}: nothing is listening there" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_a_bad_viewer_address_is_named():
    r = subprocess.run(solve_argv(Path("unused"), "--connect", "http://127.0.0.1:9876"), capture_output=True,
                       text=True, env=_env(), timeout=120)
    assert r.returncode == 2
    assert "argument --connect: viewer address 'http://127.0.0.1:9876'" in r.stderr, r.stderr


def test_the_iteration_hook_sees_every_iteration_and_changes_no_number():
    """on_iteration is called once per iteration, in order, with the row, accepted trajectory and proposal
    that end up in the result; a run with the hook has the same history and solution as one without."""
    params, _ = system_for("smoke.yaml")
    calls = []
    hooked = run_scheme(params, on_iteration=lambda k, row, q, cand: calls.append(
        (k, dict(row), q.copy(), None if cand is None else cand.copy())))
    plain_run = run_scheme(params)
    result = hooked.result
    assert [c[0] for c in calls] == [row["iteration"] for row in result.history] == list(range(len(calls)))
    for (_, row, q, cand), r, q_final, c_final in zip(calls, result.history, result.trajectories,
                                                      result.candidate_trajectories):
        assert row == r
        np.testing.assert_array_equal(q, q_final)
        assert (cand is None) == (c_final is None)
        if cand is not None:
            np.testing.assert_array_equal(cand, c_final)
    def untimed(history):                  # repr: NaN entries compare equal as text
        return repr([{k: v for k, v in row.items() if not k.startswith("time_")} for row in history])

    assert untimed(result.history) == untimed(plain_run.result.history)
    for name in ("q_m", "p_w", "theta"):
        np.testing.assert_array_equal(getattr(result.solution, name), getattr(plain_run.result.solution, name))


VULKAN_ICDS = sorted(Path("/usr/share/vulkan/icd.d").glob("*.json"))


@pytest.mark.slow
@pytest.mark.skipif(not VULKAN_ICDS, reason="no Vulkan driver: the headless viewer needs one (on Debian, the "
                    "software rasterizer lavapipe of mesa-vulkan-drivers)")
def test_a_headless_viewer_renders_the_run_while_it_goes(tmp_path):
    """A headless viewer of the locked rerun (rendering in software where there is no GPU) receives the
    recording and paints it while the solver still runs: the screenshot is taken before the process ends,
    holds more than a blank frame, and the viewer lists the run's recording."""
    port = free_port()
    viewer = ViewerClient.spawn(headless=True, port=port, executable_path=str(Path(sys.executable).parent / "rerun"))
    shot = tmp_path / "live.png"
    try:
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        argv = [sys.executable, "-m", "irs_lib", "solve", str(PARAMS / "paper.yaml"), "--set",
                "design.max_ao_iterations=1", "--quiet", "--out", str(tmp_path / "run"), "--connect", url]
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
        try:
            deadline = time.monotonic() + 300
            while not any("paper-proposed" in r.store_id for r in viewer.get_state().recordings):
                assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()[-2000:]
                time.sleep(0.2)
            viewer.save_screenshot(str(shot))
            running = proc.poll() is None
            _, stderr = proc.communicate(timeout=600)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    finally:
        viewer.quit()
    assert proc.returncode == 0, stderr[-3000:]
    assert running
    img = imread(shot)
    assert img.shape[0] >= 480 and img[..., :3].std() > 0.02


@pytest.mark.slow
def test_a_viewer_that_cannot_start_is_named(monkeypatch):
    """--spawn without a display: the native viewer cannot open a window, and the error says why."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(IrsLibError, match=r"--spawn: the rerun viewer did not start on port \d+ \(DISPLAY and "
                                          r"WAYLAND_DISPLAY are unset"):
        spawn_viewer(free_port(), wait_s=3.0)


def test_the_spawned_viewer_listens_on_loopback_unless_asked():
    """--spawn starts rerun with --bind: 127.0.0.1 by default (rerun's and rr.spawn's own default is 0.0.0.0)."""
    from irs_lib.io.recording import spawn_argv
    from irs_lib.io.viewer_address import VIEWER_BIND
    argv = spawn_argv(9877)
    assert VIEWER_BIND == "127.0.0.1" and argv[argv.index("--bind") + 1] == "127.0.0.1"
    assert argv[argv.index("--port") + 1] == "9877" and Path(argv[0]) == Path(sys.executable).parent / "rerun"
    argv = spawn_argv(9877, "0.0.0.0")
    assert argv[argv.index("--bind") + 1] == "0.0.0.0"
