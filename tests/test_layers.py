"""The package's layers are one-way: no import cycle among spacectl modules, no import of a higher layer.

Every import counts, wherever it is written (module level, in a function, under ``TYPE_CHECKING``), and so
does, for the layers, the implicit one of a subpackage's ``__init__`` (importing ``spacectl.run.expand``
runs ``spacectl/sweep/__init__.py`` first). The package root ``spacectl/__init__.py`` is the public API over
every layer and is the one module whose import by the others is not followed (each module would otherwise
depend on it); no module may import it explicitly either.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

import spacectl

PACKAGE = Path(spacectl.__file__).resolve().parent
ROOT = "spacectl"

LAYERS = ("io", "schema", "loading", "model", "controllers", "loop", "store", "runner", "views", "cli")
"""Bottom to top: a module may import its own layer and those below it, never one above."""

LAYER_OF: dict[str, str] = {
    # file I/O: YAML load and dump with positions, problems located in files, atomic writes, the version
    "files.errors": "io",
    "files.yamlio": "io",
    "files.fileio": "io",
    "_version": "io",
    "model.jitcache": "model",
    # schemas: the strict base and the file schemas (robot, scenario, sweep) with their JSON Schema
    "schema.robot": "schema",
    "schema.scenario": "schema",
    "schema.sweep": "schema",
    # loading: robot files, extends chains (merged and checked, not resolved), from:/scale:, overrides
    "formats.robot_yaml": "loading",
    "scenario.chain": "loading",
    "scenario.reuse": "loading",
    "scenario.overrides": "loading",
    # the model: the packed tree and its kernels, coordinates, Robot, payloads, references, disturbances, integrators
    "model.spatial": "model",
    "model.coordinates": "model",
    "model.tree": "model",
    "model.entry": "model",
    "model.kinematics": "model",
    "model.dynamics": "model",
    "model.payload": "model",
    "model.robot": "model",
    "model.ik": "model",
    "sim.trajectory": "model",
    "sim.disturbances": "model",
    "sim.integrators": "model",
    # the controllers: the law contract and the built-in laws
    "control": "controllers",
    "control.base": "controllers",
    "control.switching": "controllers",
    "control.ctc": "controllers",
    "control.ctc_smc": "controllers",
    "control.tde_smc": "controllers",
    "control.registry": "controllers",
    # the closed loop: the sampled-data simulation, its limits, its indicators (Eq. 43)
    "sim.loop": "loop",
    "sim.result": "loop",
    "sim.limits": "loop",
    "sim.metrics": "loop",
    # the store: run directories, what produced a run
    "store.runs": "store",
    "store.provenance": "store",
    # the runner: plan runs (a scenario resolved against its robot, a sweep's samples) and execute them
    "scenario.resolve": "runner",
    "scenario.load": "runner",
    "run.record": "runner",
    "run.executors": "runner",
    "run.interrupts": "runner",
    "run.expand": "runner",
    "store.sweep": "runner",
    "run.summary": "runner",
    "run.worker": "runner",
    "run.execute": "runner",
    # views: what reads the store (compare, report, check) or a robot file (URDF, MJCF)
    "views.compare": "views",
    "views.compare_text": "views",
    "views.check": "views",
    "views.paper": "views",
    "formats.urdf": "views",
    "formats.mjcf": "views",
    "views.report": "views",
    "views.report.collect": "views",
    "views.report.tables": "views",
    "views.report.figures": "views",
    "views.report.claims": "views",
    "views.report.paper_section": "views",
    "views.report.render": "views",
    "views.report.sweep": "views",
    "files": "io",
    "schema": "schema",
    "model": "model",
    "formats": "loading",
    "sim": "model",
    "scenario": "loading",
    "store": "store",
    "run": "runner",
    "views": "views",
    # the thin CLI: the app, its command modules, and cli.py assembling them
    "cli.app": "cli",
    "cli.stored": "cli",
    "cli.progress": "cli",
    "cli.catalog": "cli",
    "cli.files": "cli",
    "cli.runs": "cli",
    "cli.check": "cli",
    "cli.sweep": "cli",
    "cli": "cli",
}
"""The layer of every module of the package (dotted, without the ``spacectl.`` prefix)."""


def package_modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the package by dotted name without the root (a subpackage by its own name)."""
    modules = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts:
            modules[".".join(parts)] = path
    return modules


def _imports(module: str, path: Path) -> Iterator[tuple[str, int]]:
    """(dotted target, line) of every spacectl import in a module, at any depth of its code."""
    is_package = path.name == "__init__.py"
    here = [ROOT, *module.split(".")] if is_package else [ROOT, *module.split(".")[:-1]]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                yield f"{source}.{alias.name}", node.lineno  # a submodule if there is one, else a name in source


def _resolve(target: str, modules: dict[str, Path]) -> str | None:
    """The package module ``target`` names (the longest existing prefix), ``ROOT`` for the root, None if
    it is not spacectl's."""
    if target != ROOT and not target.startswith(ROOT + "."):
        return None
    parts = target.split(".")[1:]
    while parts:
        name = ".".join(parts)
        if name in modules:
            return name
        parts.pop()
    return ROOT


def import_graph(package: Path = PACKAGE, parents: bool = True) -> dict[str, dict[str, int]]:
    """``{module: {imported module: line}}``; with ``parents``, the implicit imports of the subpackages a
    module is in too (line 0: they run first, which matters to layers; not to cycles, since a package's
    ``__init__`` importing its own submodules is how packages are made)."""
    modules = package_modules(package)
    graph: dict[str, dict[str, int]] = {}
    for module, path in modules.items():
        edges: dict[str, int] = {}
        for target, line in _imports(module, path):
            name = _resolve(target, modules)
            if name is not None and name != module:
                edges.setdefault(name, line)
        parts = module.split(".")
        for i in range(1, len(parts) if parents else 1):
            edges.setdefault(".".join(parts[:i]), 0)
        graph[module] = edges
    return graph


def upward_imports(graph: dict[str, dict[str, int]], layer_of: dict[str, str]) -> list[str]:
    """Each import of a module of a higher layer (or of the package root), as ``module:line: ...``."""
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    found = []
    for module, edges in sorted(graph.items()):
        for target, line in sorted(edges.items()):
            if target == ROOT:
                found.append(f"{module}:{line}: imports the package root (the public API over every layer)")
            elif rank[layer_of[target]] > rank[layer_of[module]]:
                found.append(
                    f"{module}:{line}: {layer_of[module]} imports {target} of the higher layer {layer_of[target]}"
                )
    return found


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The import cycles among the package's modules: each strongly connected component of more than one
    module, or a module that imports itself (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w == ROOT or w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_every_module_has_a_layer() -> None:
    modules = set(package_modules())
    assert sorted(modules - set(LAYER_OF)) == [], "give each new module its layer in LAYER_OF"
    assert sorted(set(LAYER_OF) - modules) == [], "LAYER_OF names modules that are gone"
    assert set(LAYER_OF.values()) <= set(LAYERS)


def test_no_import_cycles() -> None:
    found = cycles(import_graph(parents=False))
    assert found == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_no_module_imports_a_higher_layer() -> None:
    found = upward_imports(import_graph(), LAYER_OF)
    assert found == [], "upward imports:\n" + "\n".join(found)


def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / ROOT / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / ROOT


@pytest.mark.parametrize(
    ("statement", "line"),
    [
        ("from .cli import app\n", 1),
        ("def f():\n    from . import cli\n", 2),
        ("import spacectl.cli\n", 1),
        ("from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from .cli import app\n", 4),
    ],
    ids=["module level", "in a function", "absolute", "type only"],
)
def test_an_upward_import_is_found(tmp_path: Path, statement: str, line: int) -> None:
    package = _write(tmp_path, {"__init__.py": "", "errors.py": statement, "cli.py": "from .errors import x\n"})
    graph = import_graph(package)
    assert upward_imports(graph, LAYER_OF) == [f"errors:{line}: io imports cli of the higher layer cli"]
    assert cycles(import_graph(package, parents=False)) == [["cli", "errors"]]


def test_a_subpackage_import_runs_its_init(tmp_path: Path) -> None:
    files = {"sweep/__init__.py": "from . import execute\n", "store.py": "from .sweep.spec import x\n"}
    package = _write(tmp_path, {"__init__.py": "", "sweep/execute.py": "", "sweep/spec.py": "", **files})
    graph = import_graph(package)
    assert graph["store"] == {"sweep.spec": 1}
    assert graph["sweep.spec"] == {"sweep": 0}
    layers = {"sweep": "runner", "sweep.spec": "schema", "sweep.execute": "runner", "store": "store"}
    assert upward_imports(graph, layers) == ["sweep.spec:0: schema imports sweep of the higher layer runner"]


def test_the_package_root_is_not_imported(tmp_path: Path) -> None:
    package = _write(tmp_path, {"__init__.py": "from .errors import x\n", "errors.py": "from . import __version__\n"})
    assert upward_imports(import_graph(package), LAYER_OF) == [
        "errors:1: imports the package root (the public API over every layer)"
    ]
