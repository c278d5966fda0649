"""Faults injected for real, never mocked: a Dask worker SIGKILLed while it computes a point, the scheduler
SIGKILLed mid-sweep, a results directory on a small tmpfs that fills, two ``dvc repro`` on one checkout,
two sweeps on one results directory (and the lock of a killed one), a memory limit a point cannot meet.

Each fault ends in a known state: the sweep completes with the point retried, or it stops with one line
on stderr (no traceback) and keeps its complete points, which a rerun reuses while computing only the
rest; the final files are byte-identical to an undisturbed run's.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from irs_lib.config.loading import load_params
from irs_lib.pipeline.locks import SWEEP_LOCK_FILE
from irs_lib.pipeline.reuse import code_fingerprint
from irs_lib.pipeline.sweeps import ATTEMPTS_FILE, damaged_files, point_key, sweep_points
from tests.conftest import PARAMS
from tests.helpers.cluster import (
    BIN,
    Cluster,
    Processes,
    assert_same_points,
    env,
    run_sweep_cli,
    summary_line,
    sweep_argv,
    wait_for,
)

pytestmark = pytest.mark.slow
N_POINTS = 6          # the smoke Fig. 2 sweep: 3 schemes x 2 radii


def _point_dirs(pts: Path) -> list[Path]:
    return sorted(d for d in pts.iterdir() if d.is_dir()) if pts.is_dir() else []


def _complete(pts: Path) -> list[Path]:
    return [d for d in _point_dirs(pts) if (d / "key.json").is_file()]


def _assert_intact_and_keyed(dirs: list[Path]) -> None:
    """Each point directory is complete: its files match key.json, whose key is the point's own."""
    points = {p.point_id: p for p in sweep_points(load_params(PARAMS / "fig2.yaml", base=PARAMS / "smoke.yaml"))}
    fp = code_fingerprint()
    for d in dirs:
        assert damaged_files(d) == [], d.name
        assert json.loads((d / "key.json").read_text())["key"] == point_key(points[d.name], fp), d.name


def _one_error_line(stderr: str) -> str:
    assert stderr.count("\n") == 1 and stderr.startswith("error: ") and "Traceback" not in stderr, stderr
    return stderr


def _running_point(pts: Path) -> tuple[Path, int] | None:
    """A point being computed now (an attempt marker written in the last 0.5 s, no key.json), with the pid
    of the worker process computing it."""
    now = time.time()
    for marker in pts.glob(f"*/{ATTEMPTS_FILE}"):
        try:
            fresh = now - marker.stat().st_mtime < 0.5
            lines = marker.read_text().splitlines()
        except FileNotFoundError:
            continue
        if fresh and lines and not (marker.parent / "key.json").exists():
            return marker.parent, int(lines[-1].split("@")[0])
    return None


def test_a_worker_killed_mid_point_is_retried_and_the_files_are_undisturbed(tmp_path, procs, reference):
    pytest.importorskip("distributed")
    (tmp_path / "cluster").mkdir()
    cluster = Cluster(procs, tmp_path / "cluster")
    workers = [cluster.add_workers("--no-nanny", "--nthreads", "1") for _ in range(2)]
    cluster.wait_for_workers(2)
    sweep = procs.start("sweep", sweep_argv(tmp_path / "run", "--scheduler", cluster.address))
    pts = tmp_path / "run" / "pts"
    point, pid = wait_for(lambda: _running_point(pts), 300, "a worker computing a point")
    assert pid in {w.pid for w in workers}
    os.kill(pid, signal.SIGKILL)
    assert not (point / "key.json").exists()             # it died mid-point
    assert sweep.wait(timeout=600) == 0, sweep.err.read_text()[-3000:]
    line = summary_line(sweep.log.read_text())
    assert f"{N_POINTS} computed" in line and f"0 failed; 1 retried: {point.name})" in line, line
    assert_same_points(pts, reference)
    assert not list(pts.glob(f"*/{ATTEMPTS_FILE}"))


def test_a_lost_scheduler_stops_the_sweep_in_one_line_and_a_rerun_computes_the_rest(tmp_path, procs, reference):
    pytest.importorskip("distributed")
    (tmp_path / "cluster").mkdir()
    cluster = Cluster(procs, tmp_path / "cluster")
    for _ in range(2):
        cluster.add_workers("--no-nanny", "--nthreads", "1")
    cluster.wait_for_workers(2)
    sweep = procs.start("sweep", sweep_argv(tmp_path / "run", "--scheduler", cluster.address))
    pts = tmp_path / "run" / "pts"
    wait_for(lambda: _complete(pts), 300, "a first complete point")
    Processes.kill(cluster.scheduler)
    assert sweep.wait(timeout=120) != 0
    err = _one_error_line(sweep.err.read_text())
    assert f"lost the Dask scheduler at {cluster.address}" in err and "complete and kept" in err, err
    for w in cluster.workers:                 # a worker would finish the point it holds: stop them first
        Processes.kill(w)
    kept = _complete(pts)
    assert 0 < len(kept) < N_POINTS
    _assert_intact_and_keyed(kept)
    r = run_sweep_cli(tmp_path / "run", "--workers", "2")
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"({N_POINTS - len(kept)} computed, {len(kept)} reused;" in summary_line(r.stdout)
    assert_same_points(pts, reference)


@pytest.fixture
def small_disk(tmp_path):
    """A 5 MB tmpfs mounted for the test (root only; skipped where mounting is refused)."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=5m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"mount -t tmpfs failed: {r.stderr.strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_a_full_disk_stops_in_one_line_leaves_no_partial_point_and_a_rerun_completes(small_disk, reference):
    """Ballast leaves room for about two of the six points (one is about 230 kB); deleting it frees the space."""
    st = os.statvfs(small_disk)
    ballast = small_disk / "ballast"
    ballast.write_bytes(b"\0" * (st.f_bavail * st.f_frsize - 600 * 1024))
    out = small_disk / "run"
    r = run_sweep_cli(out, "--workers", "2")
    assert r.returncode == 2
    err = _one_error_line(r.stderr)
    assert "no space left on device" in err and str(out / "pts") in err, err
    kept = _complete(out / "pts")
    assert 0 < len(kept) < N_POINTS
    assert _point_dirs(out / "pts") == kept                          # no partly written point is left
    _assert_intact_and_keyed(kept)
    assert not list(out.rglob("*.tmp")), "a temporary was left behind"
    assert not (out / "summary.csv").exists()
    ballast.unlink()
    r = run_sweep_cli(out, "--workers", "2")
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"({N_POINTS - len(kept)} computed, {len(kept)} reused;" in summary_line(r.stdout)
    assert_same_points(out / "pts", reference)


def test_two_sweeps_of_one_directory_the_second_is_refused_and_a_dead_ones_lock_is_taken_over(
        tmp_path, procs, reference):
    pts = tmp_path / "run" / "pts"
    first = procs.start("first", sweep_argv(tmp_path / "run", "--workers", "2"))
    lock = pts / SWEEP_LOCK_FILE
    wait_for(lambda: lock.is_file() and f'"pid": {first.pid}' in lock.read_text(), 120, "the first sweep's lock")
    os.killpg(first.pid, signal.SIGSTOP)           # stopped, not ended: it holds its lock however fast its points are
    second = run_sweep_cli(tmp_path / "run", "--workers", "2", timeout=120)
    assert second.returncode == 2
    err = _one_error_line(second.stderr)
    assert str(lock) in err and f"pid {first.pid} on " in err, err
    Processes.kill(first)                          # SIGKILL: its lock file stays, its flock goes with it
    assert lock.is_file()
    third = run_sweep_cli(tmp_path / "run", "--workers", "2")
    assert third.returncode == 0, third.stderr[-3000:]
    assert f"taking over the lock of a sweep that is gone (pid {first.pid} on " in third.stdout
    assert not lock.exists()
    assert_same_points(pts, reference)


# a sweep's process that holds the lock with a forked local worker busy, then waits to be killed
_HOLDER = """
import sys, time
from pathlib import Path
from irs_lib.pipeline.locks import sweep_lock
from irs_lib.pipeline.reuse import make_executor
with sweep_lock(sys.argv[1]):
    ex, submit, _ = make_executor(1, None)
    fut = submit(time.sleep, 60)
    while not fut.running():
        time.sleep(0.05)
    Path(sys.argv[2]).write_text(str([p.pid for p in ex._processes.values()][0]))
    time.sleep(120)
"""


def test_a_killed_sweeps_lock_is_free_while_its_forked_worker_still_runs(tmp_path, procs):
    """Local workers are forked from the sweep's process and inherit its lock's descriptor; they close it, so
    SIGKILLing the sweep alone (its worker still busy) frees the lock at once (irs_lib.pipeline.locks)."""
    import sys

    from irs_lib.core.errors import SweepLockedError
    from irs_lib.pipeline.locks import sweep_lock

    folder, ready = tmp_path / "pts", tmp_path / "worker.pid"
    folder.mkdir()
    holder = procs.start("holder", [sys.executable, "-c", _HOLDER, str(folder), str(ready)])
    wait_for(ready.is_file, 60, "the holder's busy worker")
    worker = int(ready.read_text())
    with pytest.raises(SweepLockedError):                 # held by the sweep's process
        with sweep_lock(folder):
            pass
    os.kill(holder.pid, signal.SIGKILL)                   # the sweep only; its worker sleeps on
    holder.wait(timeout=30)
    try:
        os.kill(worker, 0)                                 # the worker is alive ...
        taken = []
        with sweep_lock(folder, announce=taken.append):    # ... and the lock is free
            pass
        assert taken and f"pid {holder.pid} on " in taken[0]
    finally:
        os.kill(worker, signal.SIGKILL)


def test_two_dvc_repro_on_one_checkout_the_second_is_refused_and_the_first_completes(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    e = {**env(), "XDG_CACHE_HOME": str(tmp_path / "cache"), "XDG_CONFIG_HOME": str(tmp_path / "config"),
         "PATH": f"{BIN}:{os.environ.get('PATH', '')}"}
    for cmd in (["git", "init", "-q"], [str(BIN / "dvc"), "init", "-q"]):
        subprocess.run(cmd, cwd=repo, env=e, check=True, capture_output=True, timeout=120)
    (repo / "dvc.yaml").write_text("stages:\n  slow:\n    cmd: touch started && sleep 1 && echo done > out.txt\n"
                                   "    outs: [out.txt]\n")
    with open(tmp_path / "first.log", "w") as log:
        first = subprocess.Popen([str(BIN / "dvc"), "repro"], cwd=repo, env=e, stdout=log, stderr=subprocess.STDOUT,
                                 start_new_session=True)
    try:
        wait_for(lambda: (repo / "started").exists(), 120, "the first dvc repro's stage")
        os.killpg(first.pid, signal.SIGSTOP)      # held mid-stage, with its locks, while the second one tries
        second = subprocess.run([str(BIN / "dvc"), "repro"], cwd=repo, env=e, capture_output=True, text=True,
                                timeout=120)
        os.killpg(first.pid, signal.SIGCONT)
        assert second.returncode != 0
        said = second.stdout + second.stderr
        # DVC's two lock messages: the repository's lock while a command collects its stages, then each
        # output's read-write lock naming its holder while the stage runs
        assert "Unable to acquire lock" in said or (
            re.search(rf"{re.escape(str(repo / 'out.txt'))}' is busy, it is being blocked by:\s+\(PID {first.pid}\)",
                      said)), said
        assert first.wait(timeout=120) == 0, (tmp_path / "first.log").read_text()
    finally:
        Processes.kill(first)
    assert (repo / "out.txt").read_text() == "done\n"
    status = subprocess.run([str(BIN / "dvc"), "status"], cwd=repo, env=e, capture_output=True, text=True, timeout=120)
    assert "up to date" in status.stdout, status.stdout


def test_a_point_past_its_memory_limit_fails_with_its_name_and_is_not_reused(tmp_path, reference):
    """The smoke IRS-G point at D_m = 20 m with 0.01 GB beyond what its worker holds: it needs 30 to 50 MB
    more (measured: a cap of 0.03 GB fails it, 0.05 GB does not). Under the cap numpy raises MemoryError,
    or a native library that cannot allocate ends the worker (measured: a segmentation fault) and the
    point fails once its attempts are spent; either way it fails by name and the sweep completes."""
    one = ["--set", "sweep.schemes=[proposed@irs_g]", "--set", "sweep.jammer_radius_m=[20.0]"]
    name = "proposed-irs_g_D20_pm30_L2x2"
    r = run_sweep_cli(tmp_path, *one, "--max-memory-gb", "0.01")
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"1 points (1 computed, 0 reused; 0 damaged; 1 failed: {name};" in summary_line(r.stdout)
    reason = json.loads((tmp_path / "pts" / name / "failure.json").read_text())["reason"]
    assert (reason.startswith(f"MemoryLimitError: {name} needs more memory than --max-memory-gb 0.01 allows")
            or reason.startswith(f"WorkerLost: the worker process computing {name} died in each of 3 attempts")
            and "under --max-memory-gb 0.01" in reason), reason
    assert not (tmp_path / "pts" / name / "key.json").exists()
    r = run_sweep_cli(tmp_path, *one)                       # without the limit: computed, not reused
    assert r.returncode == 0, r.stderr[-3000:]
    assert "1 points (1 computed, 0 reused; 0 damaged; 0 failed;" in summary_line(r.stdout)
    assert_same_points(tmp_path / "pts", reference, names=[name])
