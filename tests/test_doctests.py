"""The ``Example:`` sections of the docstrings run (doctest), so the documentation cannot go stale.

`FAST` runs in the default suite; `SLOW` (examples that compile a solver, a panel model or a
whole atmosphere table, or draw a figure into a temporary folder) is marked slow. Modules not
listed hold only examples marked ``# doctest: +SKIP``: they need an input file (a database, a
trajectory) or minutes of compute (a glide solve, a design study, the reproduce pipeline).
"""

from __future__ import annotations

import doctest
import importlib

import pytest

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
    "prahv_jax._trajectory._transcription",
    "prahv_jax._trajectory._kkt",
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
)


def _run(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=True)
    assert result.attempted > 0, f"{name} has no runnable example"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed (see the output above)"


@pytest.mark.parametrize("name", FAST)
def test_examples_run(name):
    _run(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_slow_examples_run(name):
    _run(name)
