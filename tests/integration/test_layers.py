"""The package's architecture: subpackages in layers, imports pointing down only, no cycles, no
deferred imports except the optional ones."""

from __future__ import annotations

import ast
from pathlib import Path

import irs_lib

PACKAGE = Path(irs_lib.__file__).resolve().parent
# lower number = lower layer; a module may import only from its own layer's subpackage or lower ones
LAYERS = {"core": 0, "model": 1, "solvers": 2, "config": 3, "evaluation": 4, "design": 5, "io": 6, "pipeline": 7,
          "cli": 8, "__main__": 9, "__init__": 0}
OPTIONAL_IMPORTS = {"distributed"}        # Dask, only with a scheduler address


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS["__init__"] if len(parts) == 1 else LAYERS[parts[1]]


def import_graph() -> tuple[dict[str, set[str]], list[str]]:
    """(module -> irs_lib modules it imports, list of deferred non-optional imports 'module: name')."""
    graph, deferred = {}, []
    for path in sorted(PACKAGE.rglob("*.py")):
        mod = _module_name(path)
        tree = ast.parse(path.read_text())
        edges = set()
        top_level = set(map(id, tree.body))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
                if node.module and node.level == 0 and node.module.startswith("irs_lib"):
                    names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            if id(node) not in top_level and not (names[0].split(".")[0] in OPTIONAL_IMPORTS or names[0] == "__future__"):
                deferred.append(f"{mod}: {names[0]}")
            for name in names:
                if name.startswith("irs_lib") and name != mod:
                    edges.add(name)
        graph[mod] = edges
    known = set(graph)
    return {m: {e for e in edges if e in known} for m, edges in graph.items()}, deferred


def test_every_module_belongs_to_a_layer():
    graph, _ = import_graph()
    for mod in graph:
        _layer(mod)        # KeyError names a subpackage missing from LAYERS


def test_imports_point_down_only():
    graph, _ = import_graph()
    upward = [f"{m} (layer {_layer(m)}) imports {e} (layer {_layer(e)})"
              for m, edges in graph.items() for e in edges if _layer(e) > _layer(m)]
    assert not upward, "\n".join(upward)


def test_the_model_does_not_import_config_pipeline_or_cli():
    graph, _ = import_graph()
    for m, edges in graph.items():
        if m.startswith(("irs_lib.model", "irs_lib.core")):
            assert not [e for e in edges if e.startswith(("irs_lib.config", "irs_lib.pipeline", "irs_lib.cli"))], m


def test_no_import_cycle():
    graph, _ = import_graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for e in sorted(graph[m]):
            if state.get(e) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(e):] + [e]))
            if e not in state:
                visit(e)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_no_deferred_imports():
    _, deferred = import_graph()
    assert not deferred, "imports inside functions (move them to the top, or list them as optional):\n" + "\n".join(deferred)


def test_the_checks_can_fail(tmp_path, monkeypatch):
    """The walker finds an upward import and a cycle when they are there (a synthetic package)."""
    pkg = tmp_path / "irs_lib"
    (pkg / "model").mkdir(parents=True)
    (pkg / "design").mkdir()
    for f in ("__init__.py", "model/__init__.py", "design/__init__.py"):
        (pkg / f).write_text("")
    (pkg / "model" / "a.py").write_text("from irs_lib.design.b import x\n")
    (pkg / "design" / "b.py").write_text("from irs_lib.model.a import y\nx = 1\n")
    monkeypatch.setattr(__import__(__name__, fromlist=["PACKAGE"]), "PACKAGE", pkg)
    graph, _ = import_graph()
    assert "irs_lib.design.b" in graph["irs_lib.model.a"]
    try:
        test_imports_point_down_only()
    except AssertionError as exc:
        assert "irs_lib.model.a" in str(exc)
    else:
        raise AssertionError("the upward import was not found")
    try:
        test_no_import_cycle()
    except AssertionError as exc:
        assert "cycle" in str(exc)
    else:
        raise AssertionError("the cycle was not found")
