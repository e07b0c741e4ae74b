"""The structure holds: imports run one way (data flow), no plant knows the scenario, the data ship inside
the package, and every public module declares what it exports."""

from __future__ import annotations

import ast
import subprocess
import sys
from importlib.resources import files
from pathlib import Path

import pytest

import jsb_npc

PACKAGE = Path(jsb_npc.__file__).parent
#: lower layers never import higher ones at module level (a function may hand off upward, as result.plot does)
LAYERS = {"errors": 0, "jit": 0, "user_cache": 0, "disk_cache": 0, "units": 0, "timing": 0, "atomic": 0, "toml_io": 0, "fingerprint": 0, "package_data": 0, "json_io": 0,
          "lazy_names": 0, "aircraft_models": 0, "aircraft": 1, "control": 2, "analysis": 2.5,
          "plants": 3, "identify": 3.5, "scenario": 4, "runs": 5, "sim": 6, "report": 7, "studies": 7, "cli": 8, "command_process": 8, "__main__": 8,
          "__init__": 8}


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py"))


def _part(path: Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0].removesuffix(".py") if len(rel) > 1 or rel[0] != "__init__.py" else "__init__"


def _module_level_imports(path: Path) -> list[str]:
    """Targets (first component below jsb_npc) of the module-level imports of `path`."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PACKAGE)
    targets = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(rel.parts[:-1])[: len(rel.parts) - node.level] if node.level > 1 else list(rel.parts[:-1])
            target = (base + (node.module.split(".") if node.module else []))
            targets.append(target[0] if target else "__init__")
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("jsb_npc."):
            targets.append(node.module.split(".")[1])
    return targets


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _all_imports(path: Path, modules: set[str]) -> set[str]:
    """The package's modules `path` imports anywhere (in functions too), except under `if TYPE_CHECKING:`."""
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.dump(node.test)
                   for n in ast.walk(node)}
    here = _module_name(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in typing_only or not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            targets = [f"{module}.{a.name}" for a in node.names] + [module]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != here and not here.startswith(target + "."):  # not its own package's __init__
                found.add(target)
    return found


@pytest.mark.slow
def test_no_import_cycles_counting_imports_inside_functions():
    paths = {_module_name(p): p for p in _modules()}
    graph = {name: _all_imports(path, set(paths)) for name, path in paths.items()}
    state: dict[str, int] = {}  # 1 on the path, 2 done

    def visit(name: str, path: list[str]) -> None:
        state[name] = 1
        for target in sorted(graph[name]):
            assert state.get(target) != 1, "import cycle: " + " -> ".join(path[path.index(target):] + [target])
            if target not in state:
                visit(target, path + [target])
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_one_way(path):
    part = _part(path)
    assert part in LAYERS, f"{part}: give it a layer in LAYERS"
    for target in _module_level_imports(path):
        if target in LAYERS and target != part:
            assert LAYERS[target] <= LAYERS[part], f"{part} imports {target}"


def test_no_plant_imports_the_scenario():
    for path in (PACKAGE / "plants").glob("*.py"):
        source = path.read_text()
        assert "scenario" not in {t for t in _module_level_imports(path)} and "..scenario" not in source, path.name


@pytest.mark.parametrize("path", [p for p in _modules() if p.name != "__main__.py"],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_declares_all(path):
    tree = ast.parse(path.read_text())
    names = {t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}
    assert "__all__" in names or path.name == "__init__.py" and not any(isinstance(n, ast.ImportFrom) for n in tree.body)


def test_the_aircraft_data_and_cases_ship_inside_the_package():
    data = files("jsb_npc.aircraft_models")
    for name in ("fc1.toml", "fc2.toml", "f16.toml", "airframe.toml"):
        assert data.joinpath(name).is_file()
    for aircraft in ("npc_fc1", "npc_fc2", "npc_full"):
        assert data.joinpath(aircraft, f"{aircraft}.xml").is_file()
    shipped = sorted(p.name for p in files("jsb_npc.scenario").joinpath("cases").iterdir() if p.name.endswith(".toml"))
    assert len(shipped) == 10 and "Z1.toml" in shipped  # the 8 paper cases, F16.1 and the theory case Z1


def test_the_checkouts_own_package_finds_the_aircraft_data(tmp_path):
    """`python -m jsb_npc` in a source checkout imports its jsb_npc/, which holds no aircraft_models package (the
    wheel maps the top-level folder into it): the checkout's folder is used, not a ModuleNotFoundError."""
    checkout = Path(__file__).resolve().parents[1]
    code = ("import sys; sys.meta_path = [f for f in sys.meta_path if 'editable' not in repr(f)]; "  # no editable finder
            f"sys.path.insert(0, {str(checkout)!r}); import jsb_npc.fingerprint as f, jsb_npc.aircraft.data as d; "
            "print(f.__file__, d.aircraft_models_dir(), f.code_fingerprint())")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert done.returncode == 0, done.stderr
    module, data, _ = done.stdout.split()
    assert Path(module).parent == checkout / "jsb_npc" and Path(data) == checkout / "aircraft_models"


@pytest.mark.slow
def test_no_eval_exec_pickle_or_shell():
    for path in _modules():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in ("eval", "exec", "compile"), (path.name, node.func.id)
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] + ([node.module] if isinstance(node, ast.ImportFrom) else [])
                assert not {"pickle", "shelve", "marshal"} & set(names), path.name
            if isinstance(node, ast.keyword) and node.arg == "shell":
                assert not (isinstance(node.value, ast.Constant) and node.value.value), path.name


@pytest.mark.slow
def test_the_public_api_resolves_lazily(tmp_path):
    """`import jsb_npc` and the command line's module (whose --help, `cases` and refusals need none of it) load
    nothing heavy; every name of the package's and of `jsb_npc.runs`' __all__ is there on first use."""
    import subprocess
    import sys

    import jsb_npc.runs

    probe = ("import sys, jsb_npc, jsb_npc.cli, jsb_npc.runs;"
             "heavy = [m for m in ('pandas', 'matplotlib', 'jsbsim', 'numba', 'scipy') if m in sys.modules];"
             "print(heavy); [getattr(p, n) for p in (jsb_npc, jsb_npc.runs) for n in p.__all__]")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stderr
    assert set(jsb_npc._WHERE) == set(jsb_npc.__all__) and set(jsb_npc.runs._WHERE) == set(jsb_npc.runs.__all__)
