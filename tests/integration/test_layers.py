"""The package's architecture: subpackages in layers, imports pointing down only, no cycles, no
deferred imports except the optional ones; the analysis draws nothing (no matplotlib, not even
through another irs_lib module) and the figures import no solver, design or evaluation module."""

from __future__ import annotations

from tests.helpers import imports
from tests.helpers.imports import all_imports, closure, import_graph

# lower number = lower layer; a module may import only from its own layer's subpackage or lower ones.
# io reads and writes files (the result files included); analysis turns result files into claims,
# tables and computed sentences; figures draw them; pipeline runs the sweeps, the channel-model cache
# and the report; cli is the command line.
LAYERS = {"core": 0, "model": 1, "solvers": 2, "config": 3, "evaluation": 4, "design": 5, "io": 6, "analysis": 7,
          "figures": 8, "pipeline": 9, "cli": 10, "__main__": 11, "__init__": 0}
PLOTTING = ("matplotlib",)
COMPUTING = ("irs_lib.solvers", "irs_lib.design", "irs_lib.evaluation")


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS["__init__"] if len(parts) == 1 else LAYERS[parts[1]]


def _matches(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _in(module: str, subpackage: str) -> bool:
    return module == f"irs_lib.{subpackage}" or module.startswith(f"irs_lib.{subpackage}.")


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    return [f"{m} (layer {_layer(m)}) imports {e} (layer {_layer(e)})"
            for m, edges in graph.items() for e in edges if _layer(e) > _layer(m)]


def import_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle (its modules, the first one repeated at the end), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for e in sorted(graph[m]):
            if state.get(e) == 1:
                return stack[stack.index(e):] + [e]
            if e not in state and (found := visit(e)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def plotting_in_analysis(package=imports.PACKAGE) -> list[str]:
    """'analysis module: irs_lib module that imports matplotlib (name)' for every analysis module that
    imports matplotlib itself or through any irs_lib module it imports, directly or not."""
    graph, _ = import_graph(package)
    names = all_imports(package)
    out = []
    for m in sorted(graph):
        if _in(m, "analysis"):
            out += [f"{m}: {r} ({n})" for r in sorted(closure(graph, [m])) for n in sorted(names[r])
                    if _matches(n, PLOTTING)]
    return out


def computing_in_figures(package=imports.PACKAGE) -> list[str]:
    """'figures module: solver, design or evaluation module' for every such module a figure imports."""
    graph, _ = import_graph(package)
    return [f"{m}: {e}" for m in sorted(graph) if _in(m, "figures") for e in sorted(graph[m]) if _matches(e, COMPUTING)]


def test_every_module_belongs_to_a_layer():
    graph, _ = import_graph()
    for mod in graph:
        _layer(mod)        # KeyError names a subpackage missing from LAYERS


def test_imports_point_down_only():
    upward = upward_imports(import_graph()[0])
    assert not upward, "\n".join(upward)


def test_the_model_does_not_import_config_pipeline_or_cli():
    graph, _ = import_graph()
    for m, edges in graph.items():
        if m.startswith(("irs_lib.model", "irs_lib.core")):
            assert not [e for e in edges if e.startswith(("irs_lib.config", "irs_lib.pipeline", "irs_lib.cli"))], m


def test_no_import_cycle():
    cycle = import_cycle(import_graph()[0])
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_deferred_imports():
    _, deferred = import_graph()
    assert not deferred, ("imports inside functions (move them to the top, or list them as optional):\n"
                          + "\n".join(deferred))


def test_the_analysis_imports_no_matplotlib_even_indirectly():
    graph, _ = import_graph()
    assert any(_in(m, "analysis") for m in graph)
    found = plotting_in_analysis()
    assert not found, "\n".join(found)


def test_the_figures_import_no_solver_design_or_evaluation_module():
    graph, _ = import_graph()
    assert any(_in(m, "figures") for m in graph)
    found = computing_in_figures()
    assert not found, "\n".join(found)


def test_the_checks_can_fail(tmp_path):
    """The walker finds an upward import, a cycle, matplotlib reached from the analysis through another
    module, and a figure importing a solver, when they are there (a synthetic package)."""
    pkg = tmp_path / "irs_lib"
    for sub in ("model", "design", "solvers", "analysis", "figures", "io"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "model" / "a.py").write_text("from irs_lib.design.b import x\n")
    (pkg / "design" / "b.py").write_text("from irs_lib.model.a import y\nx = 1\n")
    (pkg / "io" / "draw.py").write_text("import matplotlib.pyplot as plt\n")
    (pkg / "analysis" / "table.py").write_text("from irs_lib.io import draw\n")
    (pkg / "solvers" / "s.py").write_text("z = 1\n")
    (pkg / "figures" / "f.py").write_text("from irs_lib.solvers.s import z\n")
    graph, _ = import_graph(pkg)
    assert "irs_lib.design.b" in graph["irs_lib.model.a"]
    assert any("irs_lib.model.a" in u for u in upward_imports(graph))
    assert "irs_lib.model.a" in import_cycle(graph)
    assert plotting_in_analysis(pkg) == ["irs_lib.analysis.table: irs_lib.io.draw (matplotlib.pyplot)"]
    assert computing_in_figures(pkg) == ["irs_lib.figures.f: irs_lib.solvers.s"]
