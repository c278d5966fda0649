"""A design's memory grows linearly in the number of slots N (not a timing test).

A design at N = 400 with the smoke profile's settings otherwise (L = 4, few samples) runs in a fresh
process that reports its own peak resident memory. Measured: 0.19 GB with the chunked evaluator and
the linear-cost P3 compilation, 3.2 GB before them (P3.4's cvxpy compilation grew as N^2: 2.7 GB
at N = 200 for P3.4 alone). The budget is linear in N, with a wide margin over the former and well
below the latter; the child's address space is capped so that a quadratic term cannot take the
machine's memory.
"""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.slow

N_SLOTS = 400
BUDGET_GB = 0.5 + 2.5e-3 * N_SLOTS          # linear in N: 1.5 GB at N = 400
ADDRESS_SPACE_CAP_GB = 8.0

CHILD = """
import json, resource, sys
cap = int(float(sys.argv[2]) * 2**30)
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
from irs_lib.config.loading import load_params
from irs_lib.design.schemes import run_scheme
run = run_scheme(load_params("params/smoke.yaml", [f"mobility.flight_time_s={0.5 * int(sys.argv[1])}"]))
print(json.dumps({"n_slots": run.system.n_slots, "events": run.result.events,
                  "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))
"""


def test_a_design_at_400_slots_stays_within_a_memory_budget_linear_in_n():
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", CHILD, str(N_SLOTS), str(ADDRESS_SPACE_CAP_GB)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["n_slots"] == N_SLOTS
    assert not result["events"], result["events"]            # e.g. a MemoryError under the cap
    assert result["peak_rss_gb"] <= BUDGET_GB, (
        f"peak RSS {result['peak_rss_gb']:.2f} GB > {BUDGET_GB:.2f} GB at N = {N_SLOTS}")
