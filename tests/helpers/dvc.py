"""A DVC repository for the pipeline tests: a committed copy of the working tree on the smoke profile,
the environment its ``dvc`` and papermill commands run in, and which stages a ``dvc`` log ran."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from tests.helpers.jupyter import provide_kernel
from tests.helpers.repository import copy_working_tree


def dvc_env(repo: Path) -> dict:
    """The environment of the commands run in ``repo``: this environment's executables first, the copy's
    package, caches and configuration inside the copy, one BLAS thread, a git identity for commits."""
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}:{env.get('PATH', '')}"
    env["PYTHONPATH"] = str(repo)
    env.update(DVC_NO_ANALYTICS="1", RERUN_ANALYTICS="0", MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1",
               OMP_NUM_THREADS="1", XDG_CACHE_HOME=str(repo / ".cache"),
               XDG_CONFIG_HOME=str(repo / ".cache" / "config"), MPLCONFIGDIR=str(repo / ".cache" / "mpl"),
               GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@localhost", GIT_COMMITTER_NAME="t",
               GIT_COMMITTER_EMAIL="t@localhost",
               # one sweep worker: the suite keeps every core busy already, and each worker process costs its imports
               IRS_LIB_WORKERS="1")
    # papermill runs the kernel the notebooks name; outside `make test` this environment may not have it
    return provide_kernel(env, repo / ".cache" / "jupyter")


def run(cmd, repo: Path, timeout: float = 3600) -> str:
    """Run ``cmd`` (a list, or a shell string) in ``repo``; its stdout and stderr, asserting it succeeded."""
    r = subprocess.run(cmd, cwd=repo, env=dvc_env(repo), capture_output=True, text=True, timeout=timeout,
                       shell=isinstance(cmd, str))
    assert r.returncode == 0, f"{cmd} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout + r.stderr


def stages_run(log: str) -> set[str]:
    """The stages a ``dvc repro`` / ``dvc exp run`` log says it ran."""
    return set(re.findall(r"Running stage '([^']+)'", log))


# the certification tolerance of a copy whose edit calls coarser_certification: 10x the profile's 1e-3 bit/s/Hz.
# The static branch and bound refines until its bracket is this narrow, most of a smoke point's time (an IRS-M
# point at D_m = 20, p_m = 0 dBm: 1.5 s at 1e-3, 0.5 s at 1e-2); the pipeline's mechanics and the checks against
# the tolerance are the same at any value, and brackets at the profile's tolerance are tested apart (tests/evaluation)
COPY_TOLERANCE_BPS_HZ = 0.01
SMOKE_EVALUATION = "evaluation:\n  volume_samples: 300\n"


def coarser_certification(repo: Path) -> None:
    """params/smoke.yaml of the copy ``repo`` certifies its worst cases to COPY_TOLERANCE_BPS_HZ."""
    f = repo / "params" / "smoke.yaml"
    text = f.read_text()
    assert text.count(SMOKE_EVALUATION) == 1, "params/smoke.yaml's evaluation block moved: update SMOKE_EVALUATION"
    f.write_text(text.replace(SMOKE_EVALUATION, f"evaluation:\n  certify_tolerance_bps_hz: {COPY_TOLERANCE_BPS_HZ}\n"
                                                "  volume_samples: 300\n"))


def smoke_repository(dst: Path, edit: Callable[[Path], None] | None = None) -> Path:
    """A git repository at ``dst``: the working tree (:func:`copy_working_tree`) with params/pipeline.yaml
    on the smoke profile, changed by ``edit(dst)`` if given, committed."""
    copy_working_tree(dst)
    (dst / "params" / "pipeline.yaml").write_text("profile: smoke\n")
    if edit is not None:
        edit(dst)
    run("git init -q && git add -A && git commit -qm smoke", dst)
    return dst
