"""Every DVC stage depends on exactly the code it imports.

A ``python -m irs_lib COMMAND ...`` stage runs the package and its command line, which imports the module of
that command only (``irs_lib.cli.COMMANDS``): its code is the irs_lib-import closure of ``irs_lib.__main__``
and of that module. A papermill stage runs
its notebook: its code is the closure of the irs_lib imports in the notebook's code cells. The closure
is expressed as dvc.yaml expresses code: a subpackage directory (``irs_lib/core``, ...) for every
subpackage with an imported module (``irs_lib/cli``, ...), a file for each top-level module
(``irs_lib/__main__.py``, ``irs_lib/__init__.py``). The check fails for a code dependency the stage does
not list and for one it lists but does not import; the other dependencies (results, params, notebooks) are not code.
"""

from __future__ import annotations

import ast
import copy
import re
from pathlib import Path

import nbformat
import yaml

from tests.conftest import ROOT
from tests.helpers.imports import PACKAGE, closure, command_modules, import_graph, imported_names

CLI_ROOT = "irs_lib.__main__"          # what `python -m irs_lib` runs (after irs_lib/__init__.py)
NOTEBOOK = re.compile(r"papermill\b.*?\s(notebooks/\S+\.ipynb)")
COMMAND = re.compile(r"python -m irs_lib\s+([\w-]+)")


def is_code(dep: str) -> bool:
    return dep == "irs_lib" or dep.startswith("irs_lib/")


def as_deps(modules, package: Path = PACKAGE) -> set[str]:
    """The dvc.yaml dependencies that hold the given modules: irs_lib/<subpackage> for a module inside a
    subpackage, irs_lib/<module>.py for a top-level module, irs_lib/__init__.py for the package itself."""
    out = set()
    for m in modules:
        parts = m.split(".")[1:]
        if not parts:
            out.add("irs_lib/__init__.py")
        elif (package / parts[0]).is_dir():
            out.add(f"irs_lib/{parts[0]}")
        else:
            out.add(f"irs_lib/{parts[0]}.py")
    return out


def notebook_imports(path: Path) -> set[str]:
    """The irs_lib modules the code cells of a notebook import (IPython magics and shell lines skipped)."""
    names = set()
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type != "code":
            continue
        source = "\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith(("%", "!")))
        names |= {n for _, ns in imported_names(ast.parse(source)) for n in ns if n.split(".")[0] == "irs_lib"}
    return names


def expanded_stages(dvc: dict) -> dict[str, dict]:
    """name -> {"cmd", "deps"} of every stage, a ``foreach`` expanded to one stage per key
    (``stage@key``, with ${key} and ${item.x} substituted)."""
    def sub(text: str, key: str, item: dict) -> str:
        return re.sub(r"\$\{(key|item\.(\w+))\}", lambda m: str(key if m.group(1) == "key" else item[m.group(2)]), text)

    out = {}
    for name, stage in dvc["stages"].items():
        if "foreach" not in stage:
            out[name] = {"cmd": stage["cmd"], "deps": list(stage.get("deps", []))}
            continue
        for key, item in stage["foreach"].items():
            out[f"{name}@{key}"] = {"cmd": sub(stage["do"]["cmd"], key, item),
                                    "deps": [sub(d, key, item) for d in stage["do"].get("deps", [])]}
    return out


def stage_code(stage: dict, graph: dict[str, set[str]], root: Path = ROOT,
               package: Path = PACKAGE) -> set[str] | None:
    """The code dependencies a stage's command imports (None: it runs no irs_lib code); graph: the
    package's import graph without the command table's edges (:func:`tests.helpers.imports.import_graph`
    with ``commands=False``)."""
    command = COMMAND.search(stage["cmd"])
    if command:
        return as_deps(closure(graph, [CLI_ROOT, command_modules(package)[command.group(1)]]), package)
    nb = NOTEBOOK.search(stage["cmd"])
    if nb:
        return as_deps(closure(graph, notebook_imports(root / nb.group(1))), package)
    return None


def stage_dep_problems(dvc_yaml: Path, root: Path = ROOT) -> list[str]:
    """One line per stage of the file ``dvc_yaml`` whose code dependencies are not exactly the code it imports."""
    graph, _ = import_graph(commands=False)
    problems = []
    for name, stage in expanded_stages(yaml.safe_load(dvc_yaml.read_text())).items():
        listed = {d for d in stage["deps"] if is_code(d)}
        needed = stage_code(stage, graph, root) or set()
        if listed - needed:
            problems.append(f"{name}: lists {sorted(listed - needed)}, which it does not import")
        if needed - listed:
            problems.append(f"{name}: imports {sorted(needed - listed)}, which dvc.yaml does not list")
    return problems


DVC_YAML = ROOT / "dvc.yaml"


def test_every_stage_depends_on_exactly_the_code_it_imports():
    problems = stage_dep_problems(DVC_YAML)
    assert not problems, "\n".join(problems)


def test_every_stage_runs_code_and_each_kind_is_derived_from_its_own_imports():
    graph, _ = import_graph(commands=False)
    stages = expanded_stages(yaml.safe_load(DVC_YAML.read_text()))
    assert [n for n, s in stages.items() if stage_code(s, graph) is None] == []
    assert {"report", "channel_models", "sweep@fig3", "notebook@fig2_trajectories", "claims_map",
            "ablations"} <= set(stages)
    # a notebook stage's code comes from its notebook, not from the command line; the command line draws nothing
    assert "irs_lib/cli" not in stage_code(stages["notebook@fig3_rate_vs_pm"], graph)
    assert "irs_lib/figures" in stage_code(stages["notebook@fig3_rate_vs_pm"], graph)
    assert "irs_lib/figures" not in stage_code(stages["report"], graph)
    # a command line stage's code is its own command's: the report loads no design code, a sweep does
    assert "irs_lib/design" not in stage_code(stages["report"], graph)
    assert "irs_lib/design" in stage_code(stages["sweep@fig3"], graph)


def _write(dvc: dict, folder: Path) -> Path:
    path = folder / "dvc.yaml"
    path.write_text(yaml.safe_dump(dvc, sort_keys=False))
    return path


def test_the_check_fails_without_one_dependency_and_with_one_too_many(tmp_path):
    dvc = yaml.safe_load(DVC_YAML.read_text())
    removed = copy.deepcopy(dvc)
    deps = removed["stages"]["report"]["deps"]
    dropped = next(d for d in deps if is_code(d))
    deps.remove(dropped)
    (tmp_path / "removed").mkdir()
    assert stage_dep_problems(_write(removed, tmp_path / "removed")) == [
        f"report: imports [{dropped!r}], which dvc.yaml does not list"]
    extra = copy.deepcopy(dvc)
    extra["stages"]["notebook"]["do"]["deps"].append("irs_lib/cli")
    (tmp_path / "extra").mkdir()
    found = stage_dep_problems(_write(extra, tmp_path / "extra"))
    assert found and all("lists ['irs_lib/cli'], which it does not import" in p for p in found)
    assert {p.split(":")[0] for p in found} == {f"notebook@{k}" for k in dvc["stages"]["notebook"]["foreach"]}
