"""The Jupyter kernel the notebooks name, and the environment's Jupyter (the one beside this Python)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tests.conftest import ROOT

JUPYTER = Path(sys.executable).parent / "jupyter"


def notebook_kernel() -> str:
    """The kernel name in the metadata of every notebook in notebooks/ (they must agree)."""
    names = {json.loads(p.read_text(encoding="utf-8"))["metadata"]["kernelspec"]["name"]
             for p in sorted((ROOT / "notebooks").glob("*.ipynb"))}
    assert len(names) == 1, f"the notebooks name different kernels: {sorted(names)}"
    return names.pop()


def jupyter(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(JUPYTER), *args], capture_output=True, text=True, env=env, timeout=120)


def kernelspecs(env: dict | None = None) -> dict:
    """``jupyter kernelspec list --json``: kernel name -> {"resource_dir", "spec"}."""
    r = jupyter("kernelspec", "list", "--json", env=env)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)["kernelspecs"]


def provide_kernel(env: dict, folder: Path) -> dict:
    """``env`` where the notebooks' kernel exists: unchanged if this environment registered it (``make venv``),
    else with a kernelspec for this Python written under ``folder`` and put on ``JUPYTER_PATH``."""
    name = notebook_kernel()
    if name in kernelspecs(env):
        return env
    spec_dir = folder / "kernels" / name
    spec_dir.mkdir(parents=True, exist_ok=True)
    (spec_dir / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": f"{name} (tests)", "language": "python"}))
    return {**env, "JUPYTER_PATH": str(folder)}
