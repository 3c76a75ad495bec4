"""The numba cache key covers every module the compiled kernels depend on, and nothing else."""

from __future__ import annotations

import ast
from pathlib import Path

from spacectl.model import jitcache as _jitcache

PACKAGE = _jitcache.PACKAGE


def _module_path(current: Path, level: int, module: str | None) -> Path:
    """The package-relative file a relative import names (a module, or a package's ``__init__``)."""
    base = current.parent
    for _ in range(level - 1):
        base = base.parent
    target = base.joinpath(*(module.split(".") if module else []))
    return target.with_suffix(".py") if target.with_suffix(".py").is_file() else target / "__init__.py"


def _is_jitted(node: ast.FunctionDef) -> bool:
    for dec in node.decorator_list:
        call = dec.func if isinstance(dec, ast.Call) else dec
        name = call.attr if isinstance(call, ast.Attribute) else getattr(call, "id", "")
        if name in ("jit", "njit"):
            return True
    return False


def _kernel_dependencies(path: Path) -> tuple[bool, set[Path]]:
    """Whether a module defines compiled functions, and the spacectl files whose names those functions use."""
    tree = ast.parse(path.read_text())
    imported: dict[str, Path] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            source = _module_path(path, node.level, node.module)
            for alias in node.names:
                as_module = _module_path(path, node.level, f"{node.module}.{alias.name}" if node.module else alias.name)
                imported[alias.asname or alias.name] = as_module if as_module.is_file() else source
    jitted = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and _is_jitted(n)]
    used = {n.id for f in jitted for n in ast.walk(f) if isinstance(n, ast.Name)}
    return bool(jitted), {imported[name] for name in used if name in imported}


def test_kernel_modules_cover_every_compiled_function_and_what_it_uses():
    listed = {PACKAGE / name for name in _jitcache.KERNEL_MODULES}
    assert all(p.is_file() for p in listed)
    for path in sorted(PACKAGE.rglob("*.py")):
        has_kernels, deps = _kernel_dependencies(path)
        rel = path.relative_to(PACKAGE)
        if has_kernels:
            assert path in listed, f"{rel} defines compiled functions but is not in KERNEL_MODULES"
            missing = {d.relative_to(PACKAGE).as_posix() for d in deps - listed}
            assert not missing, f"compiled code in {rel} uses names from {missing}, not in KERNEL_MODULES"


def test_cache_key_ignores_non_kernel_modules(tmp_path, monkeypatch):
    """Editing the CLI or the report leaves the key alone; editing a kernel changes it."""
    copy = tmp_path / "spacectl"
    for name in (*_jitcache.KERNEL_MODULES, "cli/app.py"):
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        (copy / name).write_bytes((PACKAGE / name).read_bytes())
    monkeypatch.setattr(_jitcache, "PACKAGE", copy)
    before = _jitcache.kernel_digest()
    (copy / "cli/app.py").write_text("# edited\n")
    assert _jitcache.kernel_digest() == before
    (copy / "model/dynamics.py").write_text((copy / "model/dynamics.py").read_text() + "\n# edited\n")
    assert _jitcache.kernel_digest() != before
