"""End-to-end glide on the paper model at small settings: convergence, constraints, re-simulation."""

from __future__ import annotations

import numpy as np
import pytest

from prahv_jax import US1976, paper_model, units
from prahv_jax._trajectory._glide import solve_glide
from prahv_jax._trajectory._problem import glide_problem
from prahv_jax._trajectory._verification import resimulate


@pytest.mark.slow
def test_small_glide_converges_and_resimulates():
    # the exact piecewise US76 here (the default SmoothUS1976 is exercised by the README example,
    # the notebook and `prahv reproduce --quick`)
    prob = glide_problem(paper_model(), "B(30,10-5,5)", atmosphere=US1976())
    sol = solve_glide(prob, n_segments=4, intervals_per_segment=2, steps_per_interval=4, verify=False)
    assert sol.converged, sol.message
    assert sol.max_constraint_violation <= 1e-6
    tr = sol.trajectory
    # path constraints on the dense grid (tolerance: the solver's scaled 1e-6 times the scales)
    assert np.max(tr["altitude"]) <= 60e3 + 1e-2
    assert np.max(np.abs(tr["alpha"])) <= 10 * units.DEG + 1e-6
    assert np.min(tr["speed"]) >= prob.boundary.vf - 1e-3
    # the optimum climbs towards the ceiling and rides the alpha bound (SPEC section 6)
    assert np.max(tr["altitude"]) > 55e3
    # PCHIP re-simulation with adaptive Dopri8 ends within 0.1 % of the boundary values
    r = resimulate(sol.transcription, sol.z, rtol=1e-8, atol=1e-8, n_out=101)
    assert r.altitude_error < 1e-3 and r.speed_error < 1e-3
    assert abs(r.final_mach - 5.0) / 5.0 < 1e-3
    assert sol.path_length > 5e5 and sol.final_time > 150.0


# the infeasible heating limit (converged False, message, exit 1) is tested through the CLI in
# tests/test_cli_glide.py::test_infeasible_exit_1_with_json, which covers the library path too.


def test_alpha_bound_holds_at_the_initial_time():
    # B(50,10-5,3) starts at the alpha bound: before the dense grid included t = 0 (issue 16's mend)
    # the optimum put alpha(0) = 10.49 deg at these settings (10.025 deg at the CLI's), outside the
    # bound; now alpha(0) is on it within the solver's tolerance (1e-6 of the 10 deg scale)
    from prahv_jax._trajectory._scaling import ALPHA_SCALE

    prob = glide_problem(paper_model(), "B(50,10-5,3)")
    sol = solve_glide(prob, n_segments=4, intervals_per_segment=2, steps_per_interval=4, verify=False)
    assert sol.converged, sol.message
    alpha = np.asarray(sol.trajectory["alpha"])
    tol = 1e-6 * ALPHA_SCALE
    assert alpha[0, 0] <= prob.alpha_limit + tol
    assert alpha[0, 0] >= prob.alpha_limit - 1e-3 * units.DEG  # the bound is active at t = 0
    assert np.max(np.abs(alpha)) <= prob.alpha_limit + tol
