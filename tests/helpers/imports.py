"""The package's import graph, read from the source with ast (nothing is imported): which irs_lib
modules each module imports, which imports sit inside functions, and the transitive closure of a
set of modules. Used by the layer tests and by the check that every DVC stage depends on exactly
the code it imports.

The command line imports each command's module when that command runs, by name from its table
``irs_lib.cli.COMMANDS`` (:func:`command_modules`, read from the source too): the graph has an edge from
``irs_lib.cli`` to every command module (``commands=False`` leaves them out, for the code of one command)."""

from __future__ import annotations

import ast
from pathlib import Path

import irs_lib

PACKAGE = Path(irs_lib.__file__).resolve().parent
OPTIONAL_IMPORTS = {"distributed"}        # Dask, only with a scheduler address
CLI = "irs_lib.cli"
COMMAND_TABLE = "COMMANDS"                 # irs_lib.cli's command -> module table


def command_modules(package: Path = PACKAGE) -> dict[str, str]:
    """``irs_lib.cli.COMMANDS`` (command name -> the module that runs it), read from the source; {} without one."""
    tree = ast.parse((package / "cli" / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == COMMAND_TABLE
                                                for t in node.targets):
            return dict(ast.literal_eval(node.value))
    return {}


def module_name(path: Path, package: Path = PACKAGE) -> str:
    """irs_lib.sub.mod of a source file under ``package`` (a package's __init__.py is the package)."""
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imported_names(tree: ast.AST) -> list[tuple[ast.stmt, list[str]]]:
    """(import statement, the module names it may import) for every import in ``tree``: for
    ``from irs_lib.a import b`` both irs_lib.a and irs_lib.a.b (b may be a module)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
            if node.module and node.level == 0 and node.module.startswith("irs_lib"):
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        out.append((node, names))
    return out


def import_graph(package: Path = PACKAGE, commands: bool = True) -> tuple[dict[str, set[str]], list[str]]:
    """(module -> irs_lib modules it imports, list of deferred non-optional imports 'module: name');
    ``commands``: with the edges from irs_lib.cli to the command modules of its table."""
    graph, deferred = {}, []
    for path in sorted(package.rglob("*.py")):
        mod = module_name(path, package)
        tree = ast.parse(path.read_text())
        top_level = set(map(id, tree.body))
        edges = set()
        for node, names in imported_names(tree):
            optional = names[0].split(".")[0] in OPTIONAL_IMPORTS or names[0] == "__future__"
            if id(node) not in top_level and not optional:
                deferred.append(f"{mod}: {names[0]}")
            edges |= {n for n in names if n.startswith("irs_lib") and n != mod}
        graph[mod] = edges
    if commands and CLI in graph:
        graph[CLI] |= set(command_modules(package).values())
    known = set(graph)
    return {m: {e for e in edges if e in known} for m, edges in graph.items()}, deferred


def all_imports(package: Path = PACKAGE) -> dict[str, set[str]]:
    """module -> every module name it imports, inside irs_lib or not (numpy, matplotlib.pyplot, ...)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        out[module_name(path, package)] = {n for _, names in imported_names(ast.parse(path.read_text())) for n in names}
    return out


def with_parents(modules) -> set[str]:
    """The modules and every package above them (importing irs_lib.a.b runs irs_lib and irs_lib.a first)."""
    out = set()
    for m in modules:
        parts = m.split(".")
        out |= {".".join(parts[:i]) for i in range(1, len(parts) + 1)}
    return out


def closure(graph: dict[str, set[str]], roots) -> set[str]:
    """Every module that importing ``roots`` imports (the roots and their packages included)."""
    todo, seen = list(with_parents(r for r in roots if r in graph)), set()
    while todo:
        m = todo.pop()
        if m in seen or m not in graph:
            continue
        seen.add(m)
        todo += with_parents(graph[m]) - seen
    return seen
