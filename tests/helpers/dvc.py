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
               GIT_COMMITTER_EMAIL="t@localhost")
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


def smoke_repository(dst: Path, edit: Callable[[Path], None] | None = None) -> Path:
    """A git repository at ``dst``: the working tree (:func:`copy_working_tree`) with params/pipeline.yaml
    on the smoke profile, changed by ``edit(dst)`` if given, committed."""
    copy_working_tree(dst)
    (dst / "params" / "pipeline.yaml").write_text("profile: smoke\n")
    if edit is not None:
        edit(dst)
    run("git init -q && git add -A && git commit -qm smoke", dst)
    return dst
