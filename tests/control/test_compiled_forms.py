"""Compiled forms: checked before any tick, alike on both loops, their failures named."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from scenario_edits import scenario_with as _scenario_with

from dffsm.control.compiled import CompiledForm
from dffsm.exceptions import DffsmError
from dffsm.simulation import simulate

SIMS = Path(__file__).resolve().parents[2] / "sims"


def test_a_compiled_step_of_the_wrong_signature_is_refused(tmp_path):
    source = (
        "from numba import njit\nfrom dffsm.control.compiled import CompiledController, "
        "CompiledForm\n\n@njit\ndef step(tick, tau):\n    return 0\n\n"
        "class Mine(CompiledController):\n"
        "    def compiled(self):\n        return CompiledForm(step=step)\n"
    )
    scenario = _scenario_with(tmp_path, "mine.py:Mine", source, {})
    with pytest.raises(DffsmError, match=r"step\(tick, tau\); the signature is step\(tick, gains"):
        simulate(scenario, duration=0.01)
    plain = source.replace("@njit\n", "")
    scenario = _scenario_with(tmp_path, "mine.py:Mine", plain, {})
    with pytest.raises(DffsmError, match="not a numba function: decorate it with @numba.njit"):
        simulate(scenario, duration=0.01)


PLUGINS = Path(__file__).resolve().parents[1] / "plugins"
DAMPER = f"{PLUGINS / 'damper.py'}"


def test_a_compiled_plugin_logs_its_outputs_alike_on_both_loops(tmp_path):
    scenario = _scenario_with(tmp_path, f"{DAMPER}:Damper", params={})
    fused = simulate(scenario, duration=0.05)
    objects = simulate(scenario, duration=0.05, loop="objects")
    assert fused.info["loop"] == "fused" and objects.info["loop"].startswith("objects")
    for run in (fused, objects):
        assert run.outputs == ("theta_hat",)
        # npar (2) reaches the step alike on both loops: theta_hat[0] grows by 2 h a tick
        np.testing.assert_allclose(run.theta_hat[-1, 0], 2 * 1e-3 * len(run.t), rtol=1e-12)
    np.testing.assert_array_equal(fused.theta_hat, objects.theta_hat)
    np.testing.assert_allclose(fused.tau, objects.tau, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "cls, result, loop, match",
    [
        ("Damper", 7, "auto", "Damper: seven at t=0 s"),
        ("Damper", 7, "objects", "Damper: seven at t=0 s"),
        ("Damper", 5000, "auto", r"returned 999 \(or a code beyond 1..999\)"),
        ("NoCode", 0, "auto", "compiled step of NoCode does not compile"),
        ("NoCode", 0, "objects", "compiled step of NoCode does not compile|returned None"),
    ],
)
def test_a_compiled_step_that_fails_or_returns_no_code(tmp_path, cls, result, loop, match):
    scenario = _scenario_with(tmp_path, f"{DAMPER}:{cls}", params={"result": result})
    with pytest.raises(DffsmError, match=match):
        simulate(scenario, duration=0.05, loop=loop)


class _Work(NamedTuple):
    G: object


class _State(NamedTuple):
    x: object


class _Tables(NamedTuple):
    t: object


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"work": _Work(2.5)}, r"work\.G: 2\.5 is not a shape"),
        ({"work": _Work((-1, 2))}, r"work\.G: \(-1, 2\) is not a shape"),
        ({"work": (3,)}, "work: give a NamedTuple, not tuple"),
        ({"work": _Work((1 << 20, 1 << 20))}, r"beyond the .* \(2 GiB\) a form may hold"),
        ({"needs": "J"}, "give a tuple such as"),
        ({"needs": ("X",)}, "unknown; choose among"),
        ({"outputs": {"theta_hat": "nothing"}}, "'nothing' is not a state field; state has: x"),
        ({"state": _State(1.0)}, "a state field must be an array"),
        ({"tables": _Tables(np.array([0.5]))}, "is not an integer table"),
    ],
)
def test_compiled_forms_are_checked(kwargs, match):
    """A form that cannot be laid out is refused before any tick, naming the field."""
    from dffsm.control.forms import FormLayout

    form = {"step": None, "state": _State(np.zeros(2)), **kwargs}
    with pytest.raises(DffsmError, match=match):
        FormLayout("Mine", CompiledForm(**form))


@pytest.mark.slow
@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_the_bounds_check_switch_names_a_step_that_writes_past_its_scratch(tmp_path, loop):
    """With DFFSM_BOUNDSCHECK=1 (a cache of its own: it compiles everything once) the run stops."""
    import os
    import subprocess
    import sys

    code = (
        "import dffsm, sys\n"
        "from dffsm.scenario import scenario_from_dict\n"
        "from dffsm.toml_files import read_toml\n"
        f"data = read_toml({str(SIMS / 'paper.toml')!r})\n"
        f"data['control']['controller'] = {str(PLUGINS / 'overrun.py')!r} + ':Overrun'\n"
        "s = scenario_from_dict(data, 'x.toml')\n"
        "try:\n"
        f"    dffsm.simulate(s, duration=0.01, loop={loop!r})\n"
        "except dffsm.DffsmError as exc:\n"
        "    print(exc); sys.exit(3)\n"
    )
    env = {**os.environ, "DFFSM_BOUNDSCHECK": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 3, done.stderr[-2000:]
    assert "Overrun" in done.stdout and "indexed past an array" in done.stdout
