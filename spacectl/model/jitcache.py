"""Point numba's on-disk cache at a folder keyed by the compiled code's sources, and make the small generated
modules (one per control law, one per kernel entry) that numba caches as ordinary functions.

numba keys a cached function on its own file only, so a kernel that inlines a helper from another module
would keep stale machine code after that helper changes. The cache folder is therefore keyed on every
module whose source decides the machine code (:func:`kernel_files`, computed, not listed): the modules
that define compiled functions and, transitively, the package modules whose names their compiled
functions use (``switching.SAT``, say, which numba freezes as a constant). Editing anything else (the CLI,
the store, the reports, the schemas) keeps the machine code. Must run before any kernel module is imported.

A compiled function bound to another one (the closed loop to a control law, an entry to its kernel) is a
generated module (:func:`generated_module`): a few lines of Python written into the cache folder that
import both by name, so that numba caches the pair like any function of a file, with public API only.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import importlib.util
import os
import sys
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType

import numba

from ..files.fileio import replacing

__all__ = [
    "CACHE_DIR",
    "configure",
    "generated_module",
    "import_path",
    "kernel_digest",
    "kernel_files",
    "source_digest",
]

PACKAGE = Path(__file__).resolve().parents[1]

_JIT_NAMES = ("jit", "njit")


def _is_compiled(node: ast.AST) -> bool:
    """Whether a function definition carries a decorator named jit or njit (``@jit``, ``@numba.njit(...)``)."""
    if not isinstance(node, ast.FunctionDef):
        return False
    for dec in node.decorator_list:
        call = dec.func if isinstance(dec, ast.Call) else dec
        name = call.attr if isinstance(call, ast.Attribute) else getattr(call, "id", "")
        if name in _JIT_NAMES:
            return True
    return False


def _relative_target(current: Path, level: int, dotted: str | None) -> Path | None:
    """The file a relative import names (a module or a package's ``__init__``), None if there is none."""
    base = current.parent
    for _ in range(level - 1):
        base = base.parent
    target = base.joinpath(*(dotted.split(".") if dotted else []))
    for path in (target.with_suffix(".py"), target / "__init__.py"):
        if path.is_file():
            return path
    return None


def _compiled_uses(path: Path) -> tuple[bool, set[Path]]:
    """Whether a module defines compiled functions, and the files (relative imports) of the names they use."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    imported: dict[str, Path] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            source = _relative_target(path, node.level, node.module)
            for alias in node.names:
                dotted = f"{node.module}.{alias.name}" if node.module else alias.name
                target = _relative_target(path, node.level, dotted) or source
                if target is not None:
                    imported[alias.asname or alias.name] = target
    compiled = [n for n in ast.walk(tree) if _is_compiled(n)]
    used = {n.id for f in compiled for n in ast.walk(f) if isinstance(n, ast.Name)}
    return bool(compiled), {imported[name] for name in used if name in imported}


def kernel_files(roots: Iterable[Path] | None = None) -> list[Path]:
    """The modules whose source decides the compiled machine code: ``roots`` (every module of the package
    that defines a compiled function, by default) and, transitively, the modules their compiled functions
    take names from. Sorted."""
    if roots is None:
        candidates = sorted(PACKAGE.rglob("*.py"))
        roots = [p for p in candidates if b"jit" in p.read_bytes() and _compiled_uses(p)[0]]
    files, todo = set(), list(roots)
    while todo:
        path = todo.pop()
        if path in files:
            continue
        files.add(path)
        todo.extend(_compiled_uses(path)[1])
    return sorted(files)


def _package_kernel_files(memo_dir: Path) -> list[Path]:
    """:func:`kernel_files` of the package, remembered in ``memo_dir`` under a digest of every package
    module's path, size and modification time (parsing them costs tens of ms at every start)."""
    stamps = hashlib.sha256(str(PACKAGE).encode())
    for folder, subfolders, names in os.walk(PACKAGE):  # os.walk: a fifth of Path.rglob's time here
        subfolders.sort()
        for name in sorted(n for n in names if n.endswith(".py")):
            st = os.stat(os.path.join(folder, name))
            stamps.update(f"{folder}/{name}:{st.st_size}:{st.st_mtime_ns};".encode())
    memo = memo_dir / f"kernel-files-{stamps.hexdigest()[:16]}.txt"
    with contextlib.suppress(OSError):
        return [PACKAGE / name for name in memo.read_text(encoding="utf-8").split()]
    files = kernel_files()
    with contextlib.suppress(OSError), replacing(memo) as tmp:
        tmp.write_text("".join(f"{p.relative_to(PACKAGE).as_posix()}\n" for p in files), encoding="utf-8")
    return files


def source_digest(files: Iterable[Path], root: Path | None = None) -> str:
    """sha256 (hex) over the files' paths (relative to ``root`` when given) and contents."""
    digest = hashlib.sha256()
    for path in files:
        digest.update((path.relative_to(root).as_posix() if root else str(path)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def kernel_digest(memo_dir: Path | None = None) -> str:
    """sha256 (hex) over the package-relative paths and sources of :func:`kernel_files` (found again, or
    remembered in ``memo_dir``)."""
    files = kernel_files() if memo_dir is None else _package_kernel_files(memo_dir)
    return source_digest(files, PACKAGE)


def configure() -> Path:
    """Set numba.config.CACHE_DIR (unless NUMBA_CACHE_DIR is set) and return the folder used."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacectl"
    folder = base / f"numba-{numba.__version__}-{kernel_digest(base)[:16]}"
    numba.config.CACHE_DIR = str(folder)
    return folder


CACHE_DIR = configure()


def import_path(fn: Callable) -> tuple[str, str] | None:
    """(module, name) under which a compiled function is imported (``from module import name``), or None
    for one that is not a module-level name of an imported module (a closure, say)."""
    py_func = getattr(fn, "py_func", fn)
    module, name = py_func.__module__, py_func.__qualname__
    if getattr(sys.modules.get(module), name, None) is not fn:
        return None
    return module, name


GENERATED_MTIME = 1_000_000_000
"""The modification time every generated module is given: numba stamps a cached function with its file's
time and size, so two processes that write the same module at once leave the same stamp."""

_GENERATED_LOCK = threading.Lock()


def generated_module(stem: str, source: str) -> ModuleType:
    """The module of ``source``, written once into the cache folder (atomically, under a name that carries
    ``stem`` and a digest of the source) and imported; numba caches its ``@njit(cache=True)`` functions
    beside it. Imported once per process."""
    name = f"spacectl_generated_{stem}_{hashlib.sha256(source.encode()).hexdigest()[:12]}"
    with _GENERATED_LOCK:
        module = sys.modules.get(name)
        if module is not None:
            return module
        path = CACHE_DIR / "generated" / f"{name}.py"
        if not path.is_file():
            with replacing(path) as tmp:
                tmp.write_text(source, encoding="utf-8")
                os.utime(tmp, (GENERATED_MTIME, GENERATED_MTIME))
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
        return module
