"""The ``Example:`` sections of the docstrings run (doctest), so the documentation cannot go stale.

`FAST` runs in the default suite; `SLOW` (examples that compile a solver, a panel model or a
whole atmosphere table, or draw a figure into a temporary folder) is marked slow. Every module
with an example not marked ``# doctest: +SKIP`` is in one of them (checked from the source, so a
new module's examples cannot be left out); the others need an input file (a database, a
trajectory) or minutes of compute (a glide solve, a design study, the reproduce pipeline).

Each `FAST` example runs twice: in this process (float64, as `conftest` sets it, the CLI's
default), and in a fresh interpreter with JAX's default float32, as a user who pastes it into
Python without ``jax.config.update("jax_enable_x64", True)`` runs it. There, x64 is switched off
again before each docstring's examples, so an example that needs float64 has to enable it
itself. The `SLOW` examples run once, in the float32 interpreter (the way a user runs them; the
in-process float64 run as well took another minute of the suite).
"""

from __future__ import annotations

import ast
import doctest
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from prahv_jax._distributed import local_process_environment

ROOT = Path(__file__).resolve().parents[1]

FAST = (
    "prahv_jax.units",
    "prahv_jax._safe_math",
    "prahv_jax._autodiff",
    "prahv_jax._namespace",
    "prahv_jax._cache_root",
    "prahv_jax._disk_budget",
    "prahv_jax._source_fingerprint",
    "prahv_jax._result_cache",
    "prahv_jax._models",
    "prahv_jax._six_dof._workflow",
    "prahv_jax._trajectory._program_store",
    "prahv_jax._trajectory._xla_cache",
    "prahv_jax._distributed",
    "prahv_jax._monte_carlo_blocks",
    "prahv_jax._geometry._mesh",
    "prahv_jax._geometry._quantities",
    "prahv_jax._geometry._fins",
    "prahv_jax._aero._model",
    "prahv_jax._aero._pressure",
    "prahv_jax._aero._friction",
    "prahv_jax._aero._base_drag",
    "prahv_jax._aero._panels",
    "prahv_jax._fit._polynomial",
    "prahv_jax._fit._paper",
    "prahv_jax._database._grid",
    "prahv_jax._trim",
    "prahv_jax._dynamics",
    "prahv_jax._trajectory._spline",
    "prahv_jax._trajectory._problem",
    "prahv_jax._trajectory._compile_cache",
    "prahv_jax._trajectory._background_compile",
    "prahv_jax._trajectory._transcription",
    "prahv_jax._trajectory._kkt",
    "prahv_jax._atomic",
    "prahv_jax._data_integrity",
    "prahv_jax._envelope",
    "prahv_jax._model_resolver",
    "prahv_jax._surface_heating",
    "prahv_jax._dynamics_3d",
    "prahv_jax._aero._coefficients",
    "prahv_jax._aero._component_methods",
    "prahv_jax._aero._components",
    "prahv_jax._aero._compressible_friction",
    "prahv_jax._aero._fin_mixing",
    "prahv_jax._aero._prandtl_meyer",
    "prahv_jax._aero._six_dof",
    "prahv_jax._geometry._assembly",
    "prahv_jax._fit._basis_selection",
    "prahv_jax._fit._comparison",
    "prahv_jax._fit._least_squares",
    "prahv_jax._design._batch",
    "prahv_jax._design._glide",
    "prahv_jax._design._glide_shape",
    "prahv_jax._design._nose",
    "prahv_jax._reproduce._context",
    "prahv_jax._six_dof._aero6",
    "prahv_jax._six_dof._closed_loop",
    "prahv_jax._six_dof._earth",
    "prahv_jax._six_dof._quaternion",
    "prahv_jax._six_dof._rigid_body",
    "prahv_jax._six_dof._tuning",
    "prahv_jax._trajectory._continuation",
    "prahv_jax._trajectory._glide",
    "prahv_jax._trajectory._glide_3d",
    "prahv_jax._trajectory._glide_ocp",
    "prahv_jax._trajectory._ocp",
    "prahv_jax._trajectory._reductions",
    "prahv_jax._trajectory._shuttle",
)
SLOW = (
    "prahv_jax._atmosphere",
    "prahv_jax._heating",
    "prahv_jax._geometry._profile",
    "prahv_jax._geometry._parameters",
    "prahv_jax._geometry._io",
    "prahv_jax._linearize",
    "prahv_jax._stability",
    "prahv_jax._equilibrium",
    "prahv_jax._database._sweep",
    "prahv_jax._trajectory._verification",
    "prahv_jax._trajectory._solver",
    "prahv_jax._trajectory._interior_point",
    "prahv_jax._aero._panel_model",
    "prahv_jax._aero._panel_batch",
    "prahv_jax._aero._derivatives",
    "prahv_jax._aero._surface_pressure",
    "prahv_jax._reproduce._paper_reading",
    "prahv_jax._reproduce._paper_eq12",
    "prahv_jax.plotting._heating",
    "prahv_jax.plotting._stability",
    "prahv_jax.plotting._mesh",
    "prahv_jax._database._six_dof_tables",
    "prahv_jax._database._six_dof_lookup",
    "prahv_jax._database._six_dof_files",
    "prahv_jax._trajectory._shooting",
    "prahv_jax._trajectory._ocp_solve",
    "prahv_jax._trajectory._fixed_step",
    "prahv_jax._aero._oblique_shock",
    "prahv_jax._design._surrogate",
    "prahv_jax._six_dof._monte_carlo",
    "prahv_jax._six_dof._fitted_aero",
    "prahv_jax._reproduce._stage_six_dof",
    "prahv_jax._aero._taylor_maccoll",
    "prahv_jax._geometry._mass_properties",
    "prahv_jax._design._gradients",
    "prahv_jax._six_dof._actuators",
    "prahv_jax._six_dof._autopilot",
    "prahv_jax._six_dof._linearize6",
    "prahv_jax._six_dof._vehicle",
)


FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

# A fresh interpreter (no conftest: JAX's default float32): each docstring's examples run with x64
# off, whatever an earlier docstring switched on; one JSON line per module.
_FLOAT32_RUNNER = """
import doctest, importlib, io, json, sys
import jax
for name in sys.argv[1:]:
    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=%d)
    report = io.StringIO()
    for test in doctest.DocTestFinder().find(module):
        jax.config.update("jax_enable_x64", False)
        runner.run(test, out=report.write)
    result = runner.summarize(verbose=False)
    print(json.dumps({"name": name, "attempted": result.attempted, "failed": result.failed,
                      "report": report.getvalue()}), flush=True)
""" % FLAGS


def _modules_with_examples() -> dict[str, int]:
    """Module name -> number of its examples not marked ``+SKIP`` (read from the source with `ast`)."""
    parser, found = doctest.DocTestParser(), {}
    for path in sorted((ROOT / "prahv_jax").rglob("*.py")):
        count = 0
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                text = ast.get_docstring(node, clean=True)
                count += sum(not ex.options.get(doctest.SKIP) for ex in parser.get_examples(text or ""))
        if count:
            found[".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")] = count
    return found


def _run(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=FLAGS, report=True)
    assert result.attempted > 0, f"{name} has no runnable example"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed (see the output above)"


def _run_float32(names) -> None:
    env = local_process_environment(ROOT, MPLBACKEND="Agg")
    env.pop("JAX_ENABLE_X64", None)
    proc = subprocess.run([sys.executable, "-c", _FLOAT32_RUNNER, *names], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert [r["name"] for r in results] == list(names), proc.stderr[-3000:]
    failed = [r for r in results if r["failed"] or not r["attempted"]]
    assert not failed, "examples that fail in float32 (JAX's default):\n" + "\n".join(
        f"{r['name']}: {r['failed']} of {r['attempted']} failed\n{r['report'][-3000:]}" for r in failed)


def test_every_module_with_examples_is_run():
    found = _modules_with_examples()
    # the finder: a module with runnable examples is found, one with only ``+SKIP`` examples is not
    assert found["prahv_jax._aero._pressure"] >= 2 and "prahv_jax._design._glide_optimum" not in found
    assert "doctest: +SKIP" in (ROOT / "prahv_jax" / "_design" / "_glide_optimum.py").read_text()
    missing = sorted(set(found) - set(FAST) - set(SLOW))
    assert not missing, f"modules whose examples no test runs (add them to FAST or SLOW): {missing}"
    assert len(set(FAST)) == len(FAST) and len(set(SLOW)) == len(SLOW) and not set(FAST) & set(SLOW)
    empty = sorted((set(FAST) | set(SLOW)) - set(found))
    assert not empty, f"listed modules without a runnable example: {empty}"


def test_a_float64_only_example_fails_in_the_float32_run(tmp_path, monkeypatch):
    # the check itself: an example whose printed digits need float64 fails there, and passes once
    # it enables x64 itself; an earlier docstring's switch does not carry over (doctest runs
    # `enabled` before `third`: sorted by name)
    module = tmp_path / "float64_example.py"
    module.write_text('''
def third():
    """
    >>> import jax.numpy as jnp
    >>> float(jnp.asarray(1.0) / 3.0)
    0.3333333333333333
    """


def enabled():
    """
    >>> import jax, jax.numpy as jnp
    >>> jax.config.update("jax_enable_x64", True)  # float64 digits
    >>> float(jnp.asarray(1.0) / 3.0)
    0.3333333333333333
    """
''')
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    with pytest.raises(AssertionError, match=r"float64_example: 1 of 5 failed(.|\n)*float64_example.third\n"):
        _run_float32(["float64_example"])


@pytest.mark.parametrize("name", FAST)
def test_examples_run(name):
    _run(name)


def test_examples_run_in_float32():
    _run_float32(FAST)


@pytest.mark.slow
def test_slow_examples_run_in_float32():
    _run_float32(SLOW)
