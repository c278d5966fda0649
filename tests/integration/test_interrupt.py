"""A run killed with SIGKILL at a random moment leaves nothing half-written, and its rerun gives
byte-identical solution files. `solve` keeps nothing of an earlier run in its folder, so each rerun is a whole
second run with the same parameters: the same bytes as the first."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import PARAMS

pytestmark = pytest.mark.slow
FILES = ("solution.npz", "config.json", "metrics.json", "history.csv")


def _cmd(out):
    return [sys.executable, "-m", "irs_lib", "solve", str(PARAMS / "smoke.yaml"), "--out", str(out), "--quiet"]


def _env():
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def test_killed_run_leaves_no_half_written_file_and_reruns_identically(tmp_path):
    ref = tmp_path / "ref"
    t0 = time.perf_counter()
    subprocess.run(_cmd(ref), check=True, env=_env(), capture_output=True)
    duration = time.perf_counter() - t0
    rng = np.random.default_rng(2026)
    for k, delay in enumerate(rng.uniform(0.3, max(duration, 0.6), size=3)):
        out = tmp_path / f"killed{k}"
        proc = subprocess.Popen(_cmd(out), env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(float(delay))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if out.exists():
            for f in out.iterdir():
                if f.name.endswith(".tmp"):
                    continue                                    # temporaries never carry a final name
                if f.suffix == ".json":
                    json.loads(f.read_text())                   # complete, parseable
                if f.name == "solution.npz":
                    with np.load(f) as z:
                        assert set(z.files) == {"q", "p", "theta"}
            # metrics.json, written last, marks a complete directory
            if (out / "metrics.json").exists():
                for f in FILES:
                    assert (out / f).exists()
        subprocess.run(_cmd(out), check=True, env=_env(), capture_output=True)
        assert not list(out.glob(".*.tmp"))
        for f in FILES:
            assert (out / f).read_bytes() == (ref / f).read_bytes(), (delay, f)
