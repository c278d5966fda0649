"""JupyterLab from the locked environment, and the one kernel the notebooks, papermill and make agree on.

`make venv` (so `make test`) registers the kernel inside .venv; run elsewhere (another environment,
no registration), the kernel tests skip and say so.
"""

import os
import re
import sys
from pathlib import Path

import pytest
from jupyter_client.manager import start_new_kernel

from tests.conftest import ROOT
from tests.helpers.jupyter import jupyter, kernelspecs, notebook_kernel


@pytest.fixture(scope="module")
def registered_kernel():
    name = notebook_kernel()
    specs = kernelspecs()
    if name not in specs:
        pytest.skip(f"the notebooks' kernel {name!r} is not registered for {sys.executable} "
                    f"(registered: {sorted(specs)}); `make venv` or `make kernel` registers it inside .venv, "
                    "so this runs under `make test`")
    return name, specs[name]


def test_notebooks_papermill_and_make_name_one_kernel():
    name = notebook_kernel()
    dvc_yaml = (ROOT / "dvc.yaml").read_text()
    kernels = re.findall(r"papermill\b.*?\s-k\s+(\S+)", dvc_yaml)
    assert set(kernels) == {name}, kernels
    # one papermill stage (a foreach entry or a stage of its own) per notebook
    for nb in (ROOT / "notebooks").glob("*.ipynb"):
        assert (f"notebooks/{nb.name}" in dvc_yaml
                or re.search(rf"^\s+{re.escape(nb.stem)}:\s*$", dvc_yaml, re.M)), nb.name
    assert re.search(rf"^KERNEL := {re.escape(name)}$", (ROOT / "Makefile").read_text(), re.M)


@pytest.mark.slow
def test_jupyter_lab_runs_from_the_environment():
    r = jupyter("lab", "--version")
    assert r.returncode == 0, r.stderr
    assert re.fullmatch(r"\d+\.\d+\.\d+\S*", r.stdout.strip()), r.stdout


def test_kernelspec_list_names_the_notebooks_kernel_inside_this_environment(registered_kernel):
    name, spec = registered_kernel
    r = jupyter("kernelspec", "list")
    assert r.returncode == 0 and re.search(rf"^\s*{re.escape(name)}\s", r.stdout, re.M), r.stdout
    assert Path(spec["resource_dir"]).resolve().is_relative_to(Path(sys.prefix).resolve()), spec["resource_dir"]
    assert os.path.abspath(spec["spec"]["argv"][0]) == os.path.abspath(sys.executable), spec["spec"]["argv"]


def test_the_kernel_runs_this_python_and_imports_the_project(registered_kernel):
    name, _ = registered_kernel
    km, kc = start_new_kernel(kernel_name=name, startup_timeout=120, cwd=str(ROOT))
    out = []
    try:
        reply = kc.execute_interactive("import sys, irs_lib; print(sys.executable); print(irs_lib.__file__)",
                                       timeout=120, output_hook=lambda msg: out.append(msg["content"].get("text", "")))
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)
    assert reply["content"]["status"] == "ok", reply["content"]
    executable, module = "".join(out).split()
    assert os.path.abspath(executable) == os.path.abspath(sys.executable)
    assert Path(module).resolve().is_relative_to(ROOT.resolve())
