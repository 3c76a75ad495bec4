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

LAYERS = ("files", "model", "schema", "formats", "control", "sim", "scenario", "store", "run", "views", "cli")
"""The subpackages, bottom to top: a module may import its own subpackage and those below it, never one above.
A module at the package root (``_version``) is below them all."""


def layer_of(module: str) -> str:
    """The layer of a module (dotted, without the ``spacectl.`` prefix): its top-level folder."""
    top = module.split(".")[0]
    return top if top in LAYERS else "root"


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


def upward_imports(graph: dict[str, dict[str, int]]) -> list[str]:
    """Each import of a module of a higher layer (or of the package root), as ``module:line: ...``."""
    rank = {"root": -1} | {layer: i for i, layer in enumerate(LAYERS)}
    found = []
    for module, edges in sorted(graph.items()):
        for target, line in sorted(edges.items()):
            if target == ROOT:
                found.append(f"{module}:{line}: imports the package root (the public API over every layer)")
            elif rank[layer_of(target)] > rank[layer_of(module)]:
                found.append(
                    f"{module}:{line}: {layer_of(module)} imports {target} of the higher layer {layer_of(target)}"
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


def test_every_module_lives_in_a_layer() -> None:
    """Every module is in one of the layers' folders, or is a root module that imports nothing of spacectl."""
    graph = import_graph(parents=False)
    strays = sorted(m for m in graph if layer_of(m) == "root" and graph[m])
    assert strays == [], "modules at the package root import spacectl: move them into a layer's folder"
    folders = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert folders == set(LAYERS), "every subpackage is a layer, and LAYERS names them all"


def test_no_import_cycles() -> None:
    found = cycles(import_graph(parents=False))
    assert found == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_no_module_imports_a_higher_layer() -> None:
    found = upward_imports(import_graph())
    assert found == [], "upward imports:\n" + "\n".join(found)


def test_the_model_imports_no_file_schema_and_no_yaml() -> None:
    """The model is below the schemas: it is built from its own plain description, whatever file that came from."""
    assert LAYERS.index("model") < LAYERS.index("schema") < LAYERS.index("formats")
    graph = import_graph()
    model = {m: deps for m, deps in graph.items() if layer_of(m) == "model"}
    assert model, "the model layer has modules"
    assert not [(m, d) for m, deps in model.items() for d in deps if layer_of(d) not in ("model", "files")]
    third_party = set()
    for name, path in package_modules().items():
        if layer_of(name) == "model":
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    third_party |= {alias.name.split(".")[0] for alias in node.names}
                elif isinstance(node, ast.ImportFrom) and not node.level:
                    third_party.add((node.module or "").split(".")[0])
    assert not third_party & {"pydantic", "yaml", "ruamel"}


def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / ROOT / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / ROOT


@pytest.mark.parametrize(
    ("statement", "line"),
    [
        ("from ..cli.app import app\n", 1),
        ("def f():\n    from ..cli import app\n", 2),
        ("import spacectl.cli.app\n", 1),
        ("from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from ..cli.app import app\n", 4),
    ],
    ids=["module level", "in a function", "absolute", "type only"],
)
def test_an_upward_import_is_found(tmp_path: Path, statement: str, line: int) -> None:
    files = {"files/errors.py": statement, "cli/app.py": "from ..files.errors import x\n"}
    package = _write(tmp_path, {"__init__.py": "", "files/__init__.py": "", "cli/__init__.py": "", **files})
    found = upward_imports(import_graph(package))
    assert found == [f"files.errors:{line}: files imports cli.app of the higher layer cli"]
    assert cycles(import_graph(package, parents=False)) == [["cli.app", "files.errors"]]


def test_a_subpackage_import_runs_its_init(tmp_path: Path) -> None:
    """Importing run.spec runs run/__init__.py first: what that imports counts for the importer too."""
    files = {"run/__init__.py": "from . import execute\n", "store/runs.py": "from ..run.spec import x\n"}
    package = _write(
        tmp_path, {"__init__.py": "", "store/__init__.py": "", "run/execute.py": "", "run/spec.py": "", **files}
    )
    graph = import_graph(package)
    assert graph["store.runs"] == {"run.spec": 1, "store": 0}
    assert graph["run.spec"] == {"run": 0}
    assert upward_imports(graph) == ["store.runs:1: store imports run.spec of the higher layer run"]


def test_the_package_root_is_not_imported(tmp_path: Path) -> None:
    files = {
        "__init__.py": "from .files.errors import x\n",
        "files/__init__.py": "",
        "files/errors.py": "from .. import __version__\n",
    }
    package = _write(tmp_path, files)
    assert upward_imports(import_graph(package)) == [
        "files.errors:1: imports the package root (the public API over every layer)"
    ]
