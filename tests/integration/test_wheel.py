"""The package as a lab installs it: a wheel built from the repository, installed with its declared
dependencies (constrained to the versions of environment.lock) into a fresh virtual environment,
imports and runs `irs-lib solve` outside the repository."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.conftest import PARAMS, ROOT
from tests.helpers.repository import copy_working_tree

pytestmark = pytest.mark.slow


def _run(cmd, cwd: Path, env: dict, timeout: int = 900) -> str:
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout + r.stderr


def _lock_constraints(path: Path) -> str:
    """`name==version` lines of environment.lock (hashes dropped): pip may choose only the locked versions."""
    pins = re.findall(r"^([A-Za-z0-9_.-]+==[^ \\\n]+)", (ROOT / "environment.lock").read_text(), flags=re.M)
    assert len(pins) > 100, "environment.lock has too few pins"
    path.write_text("\n".join(pins) + "\n")
    return str(path)


def test_the_wheel_installs_into_a_fresh_environment_and_solves_outside_the_repository(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1", RERUN_ANALYTICS="0")
    src = copy_working_tree(tmp_path / "src")
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp_path / "dist"),
          str(src)], tmp_path, env)
    (wheel,) = (tmp_path / "dist").glob("irs_lib-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        meta = zf.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
        entry_points = zf.read(next(n for n in names if n.endswith(".dist-info/entry_points.txt"))).decode()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: BSD-3-Clause" in meta
    assert re.search(r"^irs-lib = irs_lib\.cli:main$", entry_points, flags=re.M)
    assert not [n for n in names if n.startswith(("tests/", "benchmarks/", "notebooks/"))]

    # this environment's pip installs into the new one (--python; the new one needs no pip of its own), without
    # compiling the dependencies' bytecode: that took half the install's time (34 s of CPU against 15 s), and
    # Python compiles what `irs-lib solve` imports when it imports it
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path, env)
    py, cli = venv / "bin" / "python", venv / "bin" / "irs-lib"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", "--no-compile", "-c",
          _lock_constraints(tmp_path / "constraints.txt"), str(wheel)], tmp_path, env)

    work = tmp_path / "work"          # outside the repository: nothing of it on the path
    work.mkdir()
    for name in ("paper.yaml", "smoke.yaml"):
        (work / name).write_text((PARAMS / name).read_text())
    where = _run([str(py), "-c", "import irs_lib; print(irs_lib.__file__)"], work, env).strip()
    assert Path(where).resolve().is_relative_to(venv.resolve()), where
    out = _run([str(cli), "solve", "smoke.yaml", "--out", "run", "--no-rrd", "--quiet"], work, env)
    metrics = json.loads((work / "run" / "metrics.json").read_text())
    assert metrics["rate_per_slot_worst_bps_hz"] > 0, out
    # the console script is the module's command line
    assert _run([str(py), "-m", "irs_lib", "--help"], work, env) == _run([str(cli), "--help"], work, env)
