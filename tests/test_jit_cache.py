"""numba's compile cache is this package's own: in the user's cache folder, never inside the installed package,
whatever was imported first; NUMBA_CACHE_DIR and other libraries' caches untouched; an unwritable folder means
compiling in memory with one line saying so; a corrupted cache file is replaced, never a traceback. Each case runs
in a fresh process on a small function jitted as the core's are, and the core's own functions are checked to use
that cache."""

from __future__ import annotations

import pytest

import os
import subprocess
import sys
from pathlib import Path

import jsb_npc
from jsb_npc import jit

PACKAGE = Path(jsb_npc.__file__).parent

PROGRAM = """
import os, sys
if {numba_first}:
    import numba
from jsb_npc.jit import jit, cache_dir

@jit
def twice(x):
    return 2.0 * x

assert twice(1.5) == 3.0
print("cache", cache_dir())
print("numba_cache_dir", os.environ.get("NUMBA_CACHE_DIR"))
"""


def _python(tmp_path: Path, env: dict, numba_first: bool = False) -> subprocess.CompletedProcess:
    script = tmp_path / "user_program.py"
    script.write_text(PROGRAM.format(numba_first=numba_first))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env={**os.environ, **env})


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")}


def test_the_core_uses_this_package_cache():
    assert jit.JITTED and all(isinstance(d._cache, jit._LazyCache) for d in jit.JITTED)  # none on numba's locators
    made = [d._cache._real for d in jit.JITTED if d._cache._real is not None]  # those compiled or loaded so far
    assert made and all(isinstance(c, jit._Cache) for c in made)
    assert {Path(c.cache_path).parent for c in made} == {jit.user_cache_dir() / "numba"}  # the user's cache
    assert not _files(PACKAGE)


def test_the_cache_folder_does_not_depend_on_the_order_the_core_was_imported_in(monkeypatch):
    """`jsb-npc margins` imports the paper plant before the loop, `jsb-npc run` after it: both must find the
    functions the other cached (the folder is a hash of the functions, not of their import order)."""
    from jsb_npc.sim import build  # every module of the core imported, its functions jitted

    assert len(jit.JITTED) > 1 and build.build_simulation
    folder = jit._version()
    monkeypatch.setattr(jit, "JITTED", list(reversed(jit.JITTED)))
    assert jit._version() == folder
    monkeypatch.setattr(jit, "JITTED", jit.JITTED[1:])  # one function fewer: another folder
    assert jit._version() != folder


@pytest.mark.slow
def test_numba_imported_first_and_a_user_numba_cache_dir_change_nothing(tmp_path):
    before = _files(PACKAGE)
    user_cache = tmp_path / "users-own-numba-cache"
    out = _python(tmp_path, {"XDG_CACHE_HOME": str(tmp_path / "xdg"), "NUMBA_CACHE_DIR": str(user_cache)},
                  numba_first=True)
    assert out.returncode == 0, out.stderr
    assert f"numba_cache_dir {user_cache}" in out.stdout  # the user's setting, untouched
    ours = tmp_path / "xdg" / "jsb-npc" / "numba"
    assert _files(ours) and not user_cache.exists() and _files(PACKAGE) == before
    assert out.stderr.count("\n") == 1 and "compiling the numeric core" in out.stderr  # said once, before


@pytest.mark.slow
def test_an_unwritable_cache_folder_compiles_in_memory_with_one_line(tmp_path):
    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file where the cache folder would go")
    before = _files(PACKAGE)
    out = _python(tmp_path, {"XDG_CACHE_HOME": str(blocked)})
    assert out.returncode == 0, out.stderr
    assert "cache None" in out.stdout and _files(PACKAGE) == before and not _files(tmp_path)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot be written; compiling in memory" in lines[0]


@pytest.mark.slow
def test_a_corrupted_cache_file_is_replaced_without_a_traceback(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert _python(tmp_path, env).returncode == 0
    folder = tmp_path / "xdg" / "jsb-npc" / "numba"
    for damage in (b"", os.urandom(300)):
        files = [p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc") and "user_program" in p.name]
        assert files
        for p in files:
            p.write_bytes(damage)
        out = _python(tmp_path, env)
        assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
        assert "compiling the numeric core" in out.stderr  # compiled again, the files written anew
        assert _python(tmp_path, env).stderr == ""  # and read back from the cache


@pytest.mark.slow
def test_a_changed_global_constant_is_compiled_anew_not_loaded_stale(tmp_path):
    """numba compiles a global's value in and its own index does not see it change: the cache folder's version
    covers it, so the second program computes with its own constant."""
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    results = []
    for scale in (2.0, 3.0):
        script = tmp_path / "user_program.py"
        script.write_text(f"from jsb_npc.jit import jit\nSCALE = {scale}\n\n@jit\ndef scaled(x):\n    return SCALE * x\n\n"
                          "print(scaled(1.5))\n")
        out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                             env={**os.environ, **env})
        assert out.returncode == 0, out.stderr
        results.append(float(out.stdout))
    assert results == [3.0, 4.5]


@pytest.mark.slow
def test_reading_scenarios_runs_and_studies_does_not_load_the_compiled_core(tmp_path):
    """A study's client (plan, store, summary) and a reader of runs import no numba: the names of the states and
    controls, the controller's rules and the certificate's metrics live apart from the compiled model (tens of MB
    and seconds of import saved per client)."""
    import subprocess
    import sys

    code = ("import sys, jsb_npc.scenario, jsb_npc.runs, jsb_npc.studies.engine, jsb_npc.studies.summary; "
            "from jsb_npc import load_case; load_case('A1.2').to_dict(); print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True,
                         cwd=tmp_path)  # the installed package, not the checkout's folder
    assert out.stdout.strip() == "False"
