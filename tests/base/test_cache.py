"""Where compiled code is cached, and when a cached kernel is stale."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dffsm import _cache


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """dffsm's cache in a folder of the test's own; no NUMBA_CACHE_DIR of the user's."""
    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        monkeypatch.setattr(config, "CACHE_DIR", "")
    return tmp_path / "cache"


def write(path: Path, text: str) -> Path:
    """Write a source (each rewrite in a test changes its size: the digests key on it too)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_a_digest_covers_the_module_level_imports_and_no_more(tmp_path):
    pkg = tmp_path / "pkg"
    write(pkg / "__init__.py", "")
    a = write(
        pkg / "a.py",
        """
        from typing import TYPE_CHECKING

        from .b import twice
        from . import e

        if TYPE_CHECKING:
            from .d import Hint

        def late():
            from . import c
        """,
    )
    b = write(pkg / "b.py", "from .f import x\ndef twice(v): return 2 * v\n")
    files = {n: write(pkg / f"{n}.py", f"{n} = 1\n") for n in "cdef"}
    before = _cache.closure_digest(a)
    for name in "cd":  # imported in a function, for type checkers: not a's business
        write(files[name], f"{name} = 22\n")
        assert _cache.closure_digest(a) == before
    digests = {before}
    for edited, text in ((b, "def twice(v): return v + v\n"), (files["e"], "e = 333\n")):
        write(edited, text)  # a direct import, a submodule named by `from . import`
        digests.add(_cache.closure_digest(a))
    write(b, "from .f import x\ndef twice(v): return 2 * v\n")
    digests.add(_cache.closure_digest(a))
    write(files["f"], "f = 4444\n")  # imported by b: transitively a's
    digests.add(_cache.closure_digest(a))
    assert len(digests) == 5
    assert _cache.closure_digest(a, files["c"]) != _cache.closure_digest(a)


def test_a_kernel_module_closure_holds_no_plotting_or_cli_module():
    for module in ("dffsm.simulation.fused.kernels", "dffsm.control.controllers.adsc"):
        (path,) = [_cache._target_file(module)]
        closure = {_cache._label(p) for p in _cache._closure([path])}
        assert "dffsm/numerics/linalg.py" in closure
        assert not [p for p in closure if "playback" in p or "commands" in p or "cli" in p]
    linalg = Path(_cache.__file__).parent / "numerics" / "linalg.py"
    assert _cache.closure_digest("dffsm.numerics.linalg") == _cache.closure_digest(linalg)
    with pytest.raises(ModuleNotFoundError):
        _cache.closure_digest("dffsm.no_such_module")


def test_a_plugin_digest_covers_its_helpers_beside_it_and_the_dffsm_modules_it_uses(tmp_path):
    plug = write(
        tmp_path / "plug" / "step.py",
        """
        import helper
        import numpy
        from dffsm.numerics.linalg import cholesky_into
        """,
    )
    helper = write(tmp_path / "plug" / "helper.py", "def h(): return 1\n")
    write(tmp_path / "plug" / "other.py", "o = 1\n")
    closure = {_cache._label(p) for p in _cache._closure([plug])}
    assert str(helper) in closure and "dffsm/numerics/linalg.py" in closure
    assert not [p for p in closure if "numpy" in p]  # the installation's: not followed
    assert str(tmp_path / "plug" / "other.py") not in closure
    before = _cache.closure_digest(plug)
    write(helper, "def h(): return 22\n")
    assert _cache.closure_digest(plug) != before


def test_each_kind_of_file_has_its_cache_folder(cache_dir, tmp_path):
    linalg = Path(_cache.__file__).parent / "numerics" / "linalg.py"
    where = _cache.locate(str(linalg), "dffsm.numerics.linalg")
    assert where is not None
    assert where.folder.parent.parent == cache_dir / "numba"
    assert where.folder.parent.name.startswith("dffsm-") and where.folder.name == "numerics"
    assert where.stamp.startswith(_cache.closure_digest(linalg))
    generated = write(cache_dir / "generated" / "dffsm_fused_0123.py", "x = 1\n")
    where = _cache.locate(str(generated), "dffsm_fused_0123")
    assert where is not None and where.folder == cache_dir / "numba" / "generated"
    plug = write(tmp_path / "plug" / "step.py", "y = 1\n")
    where = _cache.locate(str(plug), "dffsm_plugin_0123_step")
    assert where is not None and where.folder.parent == cache_dir / "numba" / "plugins"
    assert _cache.locate(str(plug), "step") is None  # not a plug-in: numba's business
    assert _cache.locate("<string>", "__main__") is None


def test_a_numba_cache_dir_of_the_users_is_honoured(cache_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    config = sys.modules.get("numba.core.config")
    if config is not None:
        monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "mine"))
    linalg = Path(_cache.__file__).parent / "numerics" / "linalg.py"
    where = _cache.locate(str(linalg), "dffsm.numerics.linalg")
    assert where is not None and where.folder.is_relative_to(tmp_path / "mine" / "dffsm")


def test_bounds_checked_code_has_a_stamp_and_folder_of_its_own(cache_dir, monkeypatch):
    import numba.core.config as config

    from dffsm import _jit  # noqa: F401 - numba imported through dffsm

    monkeypatch.setattr(config, "BOUNDSCHECK", config.BOUNDSCHECK)  # restored after the test
    monkeypatch.setenv("NUMBA_BOUNDSCHECK", "")  # likewise
    linalg = str(Path(_cache.__file__).parent / "numerics" / "linalg.py")
    config.BOUNDSCHECK = None
    plain = _cache.locate(linalg)
    monkeypatch.setenv("DFFSM_BOUNDSCHECK", "1")
    _cache.configure_numba()
    assert os.environ["NUMBA_BOUNDSCHECK"] == "1" and config.BOUNDSCHECK == 1
    checked = _cache.locate(linalg)
    assert plain is not None and checked is not None
    assert checked.stamp != plain.stamp
    assert checked.folder != plain.folder and "boundscheck" in str(checked.folder)


_RUN_PLUGIN = """
import json, sys
import dffsm._jit  # dffsm's locator in place before the plug-in decorates
from dffsm.plugins import load_plugin

f = load_plugin("controller", sys.argv[1] + ":f")
value = f(3.0)
print(json.dumps({
    "value": value,
    "hits": sum(f.stats.cache_hits.values()),
    "misses": sum(f.stats.cache_misses.values()),
    "path": f.stats.cache_path,
}))
"""


def test_a_plugin_kernel_is_cached_until_its_helper_is_edited(cache_dir, tmp_path):
    folder = tmp_path / "plug"
    plug = write(
        folder / "kern.py",
        """
        import sys

        sys.path.insert(0, __file__.rsplit("/", 1)[0])  # the helper beside it
        from numba import njit

        from helper import scale


        @njit(cache=True)
        def f(x):
            return scale(x)
        """,
    )
    helper = write(folder / "helper.py", "from numba import njit\nscale = njit(lambda x: 2 * x)\n")
    env = {**os.environ, "DFFSM_CACHE_DIR": str(cache_dir)}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("DFFSM_BOUNDSCHECK", None)
    env.pop("NUMBA_BOUNDSCHECK", None)

    def run(**extra: str) -> dict:
        done = subprocess.run(
            [sys.executable, "-c", _RUN_PLUGIN, str(plug)],
            env={**env, **extra},
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.splitlines()[-1])

    first, second = run(), run()
    assert (first["misses"], first["hits"], first["value"]) == (1, 0, 6.0)
    assert (second["misses"], second["hits"], second["value"]) == (0, 1, 6.0)
    assert Path(first["path"]).parent == cache_dir / "numba" / "plugins"
    write(helper, "from numba import njit\nscale = njit(lambda x: 3 * x)  # edited\n")
    edited = run()
    assert (edited["misses"], edited["hits"], edited["value"]) == (1, 0, 9.0)
    checked = run(DFFSM_BOUNDSCHECK="1")  # a build of its own, beside the unchecked one
    assert (checked["misses"], checked["hits"]) == (1, 0)
    assert checked["path"] != edited["path"] and checked["path"].endswith("-boundscheck")
    assert run()["hits"] == 1


def _plugin_runner(cache_dir: Path, plug: Path, script: str = _RUN_PLUGIN):
    """A function that runs ``script`` on ``plug`` in a fresh process: its JSON line, as a dict."""
    env = {**os.environ, "DFFSM_CACHE_DIR": str(cache_dir)}
    for name in ("NUMBA_CACHE_DIR", "DFFSM_BOUNDSCHECK", "NUMBA_BOUNDSCHECK"):
        env.pop(name, None)

    def run() -> dict:
        done = subprocess.run([sys.executable, "-c", script, str(plug)], env=env,
                              capture_output=True, text=True, check=False)  # fmt: skip
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.splitlines()[-1])

    return run


def test_a_plugin_kernel_is_cached_until_a_helper_in_another_folder_is_edited(cache_dir, tmp_path):
    """The helper's folder is on sys.path by the plug-in's own doing; its own import follows too."""
    plug = write(
        tmp_path / "plug" / "kern.py",
        """
        import sys

        sys.path.insert(0, __file__.rsplit("/", 2)[0] + "/lib")  # a folder not the plug-in's
        from numba import njit

        from extlib import scale


        @njit(cache=True)
        def f(x):
            return scale(x)
        """,
    )
    # the helpers cached too, as the shipped example's are: each has an index of its own
    helper = _CACHED_HELPER.format
    extlib = helper(head="from deep import k", name="scale", args="x", body="k() * x")
    write(tmp_path / "lib" / "extlib.py", extlib)
    deep = write(tmp_path / "lib" / "deep.py", helper(head="", name="k", args="", body="2.0"))
    run = _plugin_runner(cache_dir, plug)
    first, second = run(), run()
    assert (first["misses"], first["hits"], first["value"]) == (1, 0, 6.0)
    assert (second["misses"], second["hits"], second["value"]) == (0, 1, 6.0)
    write(tmp_path / "lib" / "extlib.py", extlib.replace("k() * x", "k() * x + 1"))
    edited = run()
    assert (edited["misses"], edited["hits"], edited["value"]) == (1, 0, 7.0)
    write(deep, helper(head="", name="k", args="", body="3.0  # edited"))
    assert run()["value"] == 10.0  # imported by the helper, not by the plug-in
    assert run()["hits"] == 1


_CACHED_HELPER = """
from numba import njit
{head}


@njit(cache=True)
def {name}({args}):
    return {body}
"""


_RUN_TUPLE_PLUGIN = """
import json, sys
import dffsm._jit
from dffsm.plugins import load_plugin

f = load_plugin("controller", sys.argv[1] + ":f")
value = load_plugin("controller", sys.argv[1] + ":call")()
print(json.dumps({"value": value, "hits": sum(f.stats.cache_hits.values()),
                  "misses": sum(f.stats.cache_misses.values())}))
"""

_TUPLE_PLUGIN = """
from typing import NamedTuple

from numba import njit


class Gains(NamedTuple):
    k: float


@njit(cache=True)
def f(gains):
    return gains.k * {factor}


def call():
    return f(Gains(3.0))
"""


def test_an_edited_plugin_whose_kernel_takes_its_named_tuple_is_compiled_again(cache_dir, tmp_path):
    """The index names the tuple's class by the module of the old contents: a miss, no traceback."""
    plug = write(tmp_path / "plug" / "kern.py", _TUPLE_PLUGIN.format(factor="2.0"))
    run = _plugin_runner(cache_dir, plug, _RUN_TUPLE_PLUGIN)
    assert [run()["misses"], run()["hits"]] == [1, 1]
    write(plug, _TUPLE_PLUGIN.format(factor="4.0"))  # f on the same line: the same index file
    edited = run()
    assert (edited["misses"], edited["hits"], edited["value"]) == (1, 0, 12.0)
    assert run()["hits"] == 1  # the new index replaced the old one


def test_generated_modules_go_to_the_cache_folder(tmp_path, monkeypatch):
    from dffsm import _codegen

    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path / "cache"))
    assert _codegen.generated_dir() == tmp_path / "cache" / "generated"
    monkeypatch.setenv("DFFSM_CACHE_DIR", "/proc/no-such-place")  # not writable: the next one
    assert _codegen.generated_dir().is_dir()


def test_a_generated_module_is_renamed_when_a_dffsm_module_it_imports_is_edited(tmp_path,
                                                                                monkeypatch):
    """Its text is the same, but the kernels it compiles in (fused/kernels.py, say) are not."""
    from dffsm import _codegen

    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path / "cache"))
    text = "from dffsm.numerics import linalg\nX = 1\n"
    first = _codegen.load_generated("dffsm_test", text, {})
    linalg = str(Path(_cache.__file__).parent / "numerics" / "linalg.py")
    real = _cache._content_digest
    monkeypatch.setattr(_cache, "_content_digest",
                        lambda p, m, s: b"edited" if p == linalg else real(p, m, s))  # fmt: skip
    second = _codegen.load_generated("dffsm_test", text, {})
    assert first.__name__ != second.__name__ and second.X == 1
    assert _cache.text_digest("import numpy\nimport json\n") == _cache.text_digest("")
