"""The layers read bottom-up: the import graph of the packages (read from the sources with ast, not
by importing) has no cycle, each package imports only from its own layer and those below it, and
no module imports inside a function except the optional dependencies listed here."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: where each installed package's sources are (pyproject.toml's package-dir)
SOURCES = {"wbc": ROOT / "wbc", "wbc.tasks": ROOT / "tasks", "wbc.robots": ROOT / "robots"}
GROUND = "ground"  #: the modules at wbc/'s top level: linalg, geometry, checks, ...
#: bottom to top; a package may import from its own layer and those before it
LAYERS = [
    {GROUND},
    {"wbc.model"},
    {"wbc.collision"},
    {"wbc.robots"},  # the robot library: specs read by wbc.model.spec, their [[world]] by wbc.collision.environment
    {"wbc.state"},
    {"wbc.qp"},
    {"wbc.control", "wbc.kinematic"},
    {"wbc.tasks"},
    {"wbc.sim"},
    {"wbc.viz"},
    {"wbc"},  # the package's __init__: the public names of every layer below
    {"wbc.cli", "wbc.demo", "wbc.warmup"},  # on top: they may use the public names
]
#: imports allowed inside a function: optional dependencies, imported where used, each with its reason
OPTIONAL = {
    "scipy": "the convex hulls of the skeleton fit (wbc.model.fit, wbc skeleton): its import takes 0.3-0.4 s that "
             "import wbc and the controllers do not need",
    "qpsolvers": "the qpsolvers backends (QPSolversBackend, available_solvers): its import takes 0.3 s, imported "
                 "on first use so that import wbc and the default solvers do not pay it",
    "mujoco": "the MuJoCo plant's engine, a dev extra (Simulator(engine='mujoco'))",
    "distributed": "Dask's distributed scheduler for campaigns on a cluster, the extra 'campaign' (run_campaign)",
}


def modules() -> dict[str, tuple[Path, bool]]:
    """{module name: (file, is a package's __init__)} for every module of the installed packages."""
    out = {}
    for package, folder in SOURCES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if package == "wbc" and parts[0] in ("tasks", "robots") or "__pycache__" in parts:
                continue
            init = parts[-1] == "__init__"
            out[".".join([package, *(parts[:-1] if init else parts)])] = (path, init)
    return out


MODULES = modules()


def layer_package(module: str) -> str:
    """The package a module counts for: wbc.<sub> for the modules of a subpackage (wbc.tasks and
    wbc.robots included), GROUND for the other modules at wbc/'s top level, wbc for its __init__."""
    parts = module.split(".")
    if len(parts) == 1:
        return "wbc"
    if (ROOT / "wbc" / parts[1]).is_dir() or parts[1] in ("tasks", "robots") or parts[1] in ("cli", "demo", "warmup"):
        return ".".join(parts[:2])
    return GROUND


def imports(module: str) -> list[tuple[str, int, bool]]:
    """(imported module, line, inside a function) for each import statement of a module, relative
    imports resolved; `from a import b` counts as a.b when that is a module, else as a."""
    path, init = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    out = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    package = module.split(".") if init else module.split(".")[:-1]
                    base = ".".join(package[:len(package) - child.level + 1] + ([base] if base else []))
                for a in child.names:
                    out.append((f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base, child.lineno,
                                in_function))
            visit(child, inner)

    visit(tree, False)
    return out


def package_graph() -> dict[str, dict[str, list[str]]]:
    """{package: {package it imports: ["module:line", ...]}} over the library's own modules."""
    graph: dict[str, dict[str, list[str]]] = {}
    for module in MODULES:
        here = layer_package(module)
        graph.setdefault(here, {})
        for name, line, _ in imports(module):
            target = name
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if not target or layer_package(target) == here:
                continue
            where = graph[here].setdefault(layer_package(target), [])
            if f"{module}:{line}" not in where:
                where.append(f"{module}:{line}")
    return graph


def find_cycle(graph: dict[str, dict[str, list[str]]]) -> list[str] | None:
    """A cycle of the graph as [a, b, ..., a], or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in graph.get(node, {}):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_sources_are_found():
    assert {"wbc.linalg", "wbc.geometry", "wbc.checks", "wbc.qp.active_set", "wbc.tasks.base",
            "wbc.robots"} <= set(MODULES)
    known = set().union(*LAYERS)
    assert {layer_package(m) for m in MODULES} <= known, "a package without a layer: add it to LAYERS"


def test_the_package_graph_has_no_cycle():
    graph = package_graph()
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle " + " -> ".join(cycle) + ": " + "; ".join(
        f"{a} -> {b} at {', '.join(graph[a][b])}" for a, b in zip(cycle, cycle[1:], strict=False))


def test_the_cycle_finder_finds_one():
    assert find_cycle({"a": {"b": []}, "b": {"c": []}, "c": {"a": []}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b": []}, "b": {}, "c": {"a": []}}) is None


@pytest.mark.parametrize("package", sorted({layer_package(m) for m in MODULES}))
def test_each_package_imports_only_from_its_layer_and_below(package):
    level = {p: k for k, layer in enumerate(LAYERS) for p in layer}
    upward = {target: where for target, where in package_graph().get(package, {}).items()
              if level[target] > level[package]}
    assert not upward, f"{package} (layer {level[package]}) imports from higher layers: {upward}"


def test_no_import_inside_a_function_but_optional_dependencies():
    local = [f"{m}:{line} imports {name}" for m in MODULES for name, line, inside in imports(m)
             if inside and name.partition(".")[0] not in OPTIONAL]
    assert not local, "imports inside functions (move them to the module's top, or the code to its layer): " + \
        "; ".join(local)
