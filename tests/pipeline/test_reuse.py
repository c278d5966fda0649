"""Per-point reuse: the code fingerprint covers exactly the code that computes designs and rates."""

import os
import re

import pytest

from irs_lib.core.errors import IrsLibError
from irs_lib.pipeline import reuse
from irs_lib.pipeline.reuse import WORKERS_ENV, default_workers


def test_the_fingerprint_covers_every_computing_module_recursively():
    """Every module of every subpackage is fingerprinted except the folders and files named in
    FINGERPRINT_EXCLUDED, and a change to a fingerprinted file changes the fingerprint."""
    rel = {f.relative_to(reuse.PACKAGE_DIR).as_posix() for f in reuse.fingerprinted_modules()}
    every = {f.relative_to(reuse.PACKAGE_DIR).as_posix() for f in reuse.PACKAGE_DIR.rglob("*.py")}
    excluded = every - rel
    assert {"cli/__init__.py", "cli/sweep.py", "io/viewer_address.py", "io/recording.py", "io/results.py",
            "__main__.py", "pipeline/sweeps.py", "analysis/claims.py", "figures/style.py"} <= excluded
    folders = [ex for ex in reuse.FINGERPRINT_EXCLUDED if ex.endswith("/")]
    assert all(x in reuse.FINGERPRINT_EXCLUDED or x.startswith(tuple(folders)) for x in excluded)
    for needed in ("model/channels.py", "solvers/trajectory/p34.py", "solvers/phases/bcd.py", "evaluation/evaluate.py",
                   "design/ao.py", "config/schema.py", "io/solution.py", "core/units.py"):
        assert needed in rel, needed


def test_the_fingerprint_moves_with_the_code(tmp_path, monkeypatch):
    pkg = tmp_path / "irs_lib"
    for f in ("model/a.py", "pipeline/p.py", "analysis/t.py", "figures/f.py", "io/recording.py", "io/results.py",
              "cli/c.py"):
        (pkg / f).parent.mkdir(parents=True, exist_ok=True)
        (pkg / f).write_text("x = 1\n")
    monkeypatch.setattr(reuse, "PACKAGE_DIR", pkg)
    base = reuse.code_fingerprint()
    for f in ("pipeline/p.py", "analysis/t.py", "figures/f.py", "io/results.py", "cli/c.py"):
        (pkg / f).write_text("x = 2\n")
    assert reuse.code_fingerprint() == base
    (pkg / "model" / "a.py").write_text("x = 2\n")
    assert reuse.code_fingerprint() != base


def test_the_default_number_of_workers_comes_from_irs_lib_workers(monkeypatch):
    monkeypatch.delenv(WORKERS_ENV, raising=False)
    assert default_workers() == (os.cpu_count() or 1)
    monkeypatch.setenv(WORKERS_ENV, "3")
    assert default_workers() == 3
    for bad in ("0", "-1", "two", "1.5"):
        monkeypatch.setenv(WORKERS_ENV, bad)
        with pytest.raises(IrsLibError, match=f"{WORKERS_ENV}='{re.escape(bad)}'.*whole number >= 1"):
            default_workers()
