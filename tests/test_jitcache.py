"""The numba cache key covers the modules the compiled code comes from (found, not listed), and nothing else;
the generated modules that bind a loop to a law or an entry to a kernel are written once and cached."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba.extending import is_jitted

from spacectl.model import jitcache

PACKAGE = jitcache.PACKAGE


def _package_copy(tmp_path: Path, monkeypatch) -> Path:
    copy = tmp_path / "spacectl"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(jitcache, "PACKAGE", copy)
    return copy


def test_kernel_files_follow_the_names_compiled_code_uses(tmp_path, monkeypatch):
    """A module with a compiled function is a kernel file, and so is a module it takes a constant from
    (numba freezes it into the machine code); a module it imports only for Python code is not."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "consts.py").write_text("K = 2.0\n")
    (pkg / "python_only.py").write_text("def describe():\n    return 'no numba here'\n")
    (pkg / "kernel.py").write_text(
        "from numba import njit\n\nfrom .python_only import describe\nfrom .sub.consts import K\n\n\n"
        "@njit(cache=True)\ndef f(x):\n    return K * x\n\n\ndef g():\n    return describe()\n"
    )
    monkeypatch.setattr(jitcache, "PACKAGE", pkg)
    assert jitcache.kernel_files() == [pkg / "kernel.py", pkg / "sub" / "consts.py"]


def test_every_module_with_compiled_code_is_a_kernel_file():
    """Seen from the imported package: each module that defines a numba function is in the key."""
    files = set(jitcache.kernel_files())
    defining = set()
    for info in pkgutil.walk_packages([str(PACKAGE)], "spacectl."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if is_jitted(value) and value.py_func.__module__ == module.__name__:
                defining.add(Path(module.__file__))
    assert PACKAGE / "model" / "dynamics.py" in defining
    assert defining <= files, sorted(p.relative_to(PACKAGE).as_posix() for p in defining - files)
    assert PACKAGE / "cli" / "app.py" not in files


def test_cache_key_ignores_non_kernel_modules(tmp_path, monkeypatch):
    """Editing the CLI leaves the key alone; editing a kernel, or adding a module with compiled code,
    changes it."""
    copy = _package_copy(tmp_path, monkeypatch)
    before = jitcache.kernel_digest()
    (copy / "cli" / "app.py").write_text("# edited\n")
    assert jitcache.kernel_digest() == before
    dynamics = copy / "model" / "dynamics.py"
    dynamics.write_text(dynamics.read_text() + "\n# edited\n")
    edited = jitcache.kernel_digest()
    assert edited != before
    (copy / "sim" / "extra.py").write_text("from ..model.spatial import jit\n\n\n@jit\ndef one():\n    return 1.0\n")
    assert jitcache.kernel_digest() != edited


def test_the_remembered_kernel_files_follow_an_edit(tmp_path, monkeypatch):
    copy = _package_copy(tmp_path, monkeypatch)
    memo = tmp_path / "memo"
    assert jitcache.kernel_digest(memo) == jitcache.kernel_digest()
    assert len(list(memo.iterdir())) == 1
    (copy / "sim" / "extra.py").write_text("from numba import njit\n\n\n@njit\ndef one():\n    return 1.0\n")
    assert jitcache.kernel_digest(memo) == jitcache.kernel_digest()
    assert copy / "sim" / "extra.py" in jitcache.kernel_files()


def test_a_generated_module_is_written_once_and_imported_once(tmp_path, monkeypatch):
    monkeypatch.setattr(jitcache, "CACHE_DIR", tmp_path)
    source = "VALUE = 41 + 1\n"
    module = jitcache.generated_module("test_once", source)
    assert module.VALUE == 42 and jitcache.generated_module("test_once", source) is module
    path = Path(module.__file__)
    assert path.parent == tmp_path / "generated" and path.read_text() == source
    assert path.stat().st_mtime == jitcache.GENERATED_MTIME  # the same numba stamp for every writer
    other = jitcache.generated_module("test_once", "VALUE = 7\n")
    assert other.VALUE == 7 and Path(other.__file__) != path  # another source, another module
    assert [p.name for p in path.parent.iterdir() if p.name.startswith(".")] == []  # nothing half-written
    for name in (module.__name__, other.__name__):
        sys.modules.pop(name)


PLUGIN = Path(__file__).parent / "plugin_pd"

FRESH_RUN = """
import dataclasses, json, logging, sys
from pathlib import Path
import spacectl
from spacectl.scenario.load import load_scenario
import spacectl_pd_plugin as plugin

notices = []
handler = logging.Handler(logging.INFO)
handler.emit = lambda record: notices.append(record.getMessage().split()[0])  # "compiling" or "loading"
logging.getLogger("spacectl").addHandler(handler)
logging.getLogger("spacectl").setLevel(logging.INFO)
scenario = load_scenario(Path(sys.argv[1]))
sim = scenario.spec.simulation.model_copy(update={"duration": 0.01})
config = plugin.PDConfig(type="pd_jit", period=0.002, kp=100.0, kd=10.0)
controllers = {"pd_jit": plugin.JIT_TYPE.build("pd_jit", config, scenario.robot)}
spec = scenario.spec.model_copy(update={"simulation": sim})
scenario = dataclasses.replace(scenario, spec=spec, controllers=controllers)
for _ in range(2):
    run = spacectl.simulate(scenario, "pd_jit")
print(json.dumps({"phases": [n for n in notices if n in ("compiling", "loading")], "F": run.F[-1].tolist()}))
"""


@pytest.mark.slow
def test_a_third_party_law_is_compiled_once_then_loaded_by_later_processes(tmp_path):
    """The jitted plugin's loop: the first process compiles or loads it, a later process loads it from the
    cache (numba's own cache, through the generated module) and computes the same forces."""
    script = tmp_path / "fresh_run.py"
    script.write_text(FRESH_RUN)
    case_a = Path(__file__).parents[1] / "scenarios" / "paper" / "case_a.yaml"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(PLUGIN), os.environ.get("PYTHONPATH", "")])}
    runs = []
    for _ in range(2):
        out = subprocess.run([sys.executable, str(script), str(case_a)], env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        runs.append(json.loads(out.stdout))
    assert runs[0]["phases"] in (["compiling"], ["loading"])  # the second run of a process announces nothing
    assert runs[1]["phases"] == ["loading"]
    assert runs[1]["F"] == runs[0]["F"]


@pytest.fixture
def pd_case_a(monkeypatch):
    """Case A shortened to 10 ms, and the plugin's jitted PD controller for it."""
    import dataclasses

    from spacectl.scenario.load import load_scenario

    monkeypatch.syspath_prepend(str(PLUGIN))
    import spacectl_pd_plugin as plugin

    scenario = load_scenario(Path(__file__).parents[1] / "scenarios" / "paper" / "case_a.yaml")
    sim = scenario.spec.simulation.model_copy(update={"duration": 0.01})
    scenario = dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"simulation": sim}))
    config = plugin.PDConfig(type="pd_jit", period=0.002, kp=100.0, kd=10.0)
    return scenario, plugin.JIT_TYPE.build("pd_jit", config, scenario.robot)


def test_a_kernel_not_importable_by_name_gets_an_entry_compiled_in_the_process(paper_robot):
    from numba import njit

    from spacectl.model.entry import entry_for
    from spacectl.model.tree import make_workspace

    def scaled_mass(model, data, factor):
        return factor * model.mass[0]

    kernel = njit(scaled_mass)  # a local function: no module-level name to import it by
    data, _ = make_workspace(paper_robot.model)
    assert entry_for(kernel)(data, (2.0,)) == 2.0 * paper_robot.model.mass[0]


@pytest.mark.slow
def test_a_closure_law_runs_the_compiled_loop_uncached(pd_case_a):
    """A jitted law without an importable name gets the loop compiled in the process, and the same forces
    as the same law importable by name."""
    import dataclasses

    import spacectl_pd_plugin as plugin
    from numba import njit

    import spacectl

    law = njit(plugin.pd_jit_law.py_func)  # the plugin's law, as a closure would be: no importable name
    scenario, controller = pd_case_a
    runs = []
    for c in (controller, dataclasses.replace(controller, law=law)):
        runs.append(spacectl.simulate(dataclasses.replace(scenario, controllers={"pd_jit": c}), "pd_jit"))
    np.testing.assert_array_equal(runs[1].F, runs[0].F)
