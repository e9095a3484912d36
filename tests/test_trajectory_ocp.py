"""The generic optimal-control interface: derivatives against finite differences, an analytic optimum
through the batched solver, input errors."""

from __future__ import annotations

import collections
import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax import PrahvInputError
from prahv_jax._trajectory._ocp import OptimalControlProblem, Variable
from prahv_jax._trajectory._ocp_solve import solve_ocp, solve_ocp_batch, solver_program
from prahv_jax._trajectory._shooting import ShootingTranscription
from prahv_jax._trajectory._solver import SolverOptions


def _test_problem():
    """A small problem using every feature: parameter, Lagrange and Mayer costs, end condition,
    path constraints (one nonlinear in the control, so its rows at t = 0 have Jacobians and Hessians),
    state / control / parameter bounds, time-dependent dynamics, free t_f."""
    return OptimalControlProblem(
        states=(Variable("x", 2.0), Variable("y", 1.0, -5.0, 5.0), Variable("v", 1.0)),
        controls=(Variable("theta", 0.5, -1.2, 1.2),),
        parameters=(Variable("k", 1.0, 0.1, 3.0),),
        dynamics=lambda t, x, u, p: jnp.stack([x[2] * jnp.cos(u[0]), x[2] * jnp.sin(u[0]), -p[0] * jnp.sin(u[0]) + 0.1 * t]),
        initial_state=jnp.array([0.0, 0.0, 1.0]),
        final_state=jnp.array([1.0, 0.3, 1.0]),
        final_fixed=(0,),
        final_time=Variable("t_f", 1.0, 0.5, 4.0),
        lagrange=lambda t, x, u, p: u[0] ** 2 + 0.1 * x[2] ** 2,
        mayer=lambda tf, xf, p: -xf[1] ** 2 + 0.2 * tf * p[0] ** 2,
        path_constraints=lambda t, x, u, p: jnp.stack([x[2] - 2.0, x[1] * x[2] - 1.5, jnp.sin(u[0]) ** 2 * (1.0 + 0.2 * t) - 0.9]),
        final_constraints=lambda tf, xf, p: jnp.stack([xf[1] - 0.5 * xf[0] ** 2 * p[0]]),
        integrals=lambda t, x, u, p: jnp.stack([x[2]]),
    )


def test_sizes_and_layout():
    tr = ShootingTranscription(_test_problem(), n_segments=3, intervals_per_segment=2, steps_per_interval=2)
    assert tr.n_variables == 3 * 4 + 7 + 1 + 1
    assert tr.n_local == 3 + 1 + 1 + (2 + 3)
    # dense: 3 user + 2 state bounds (y) + 2 control bounds; node rows for y at 4 nodes except node 0 (fixed)
    assert tr.n_path == 7
    assert tr.n_eq == 3 * 3 + 3 + 1 + 1
    # the 3 user path constraints at t = 0, the dense grid, node y bounds, control-node bounds, p and t_f bounds
    assert tr.n_ineq == 3 + 3 * 4 * 7 + 2 * 3 + 2 * 7 + 2 + 2
    one = ShootingTranscription(dataclasses.replace(tr.problem, path_at_initial_time=(2,)), n_segments=3,
                                intervals_per_segment=2, steps_per_interval=2)
    assert one.n_ineq == tr.n_ineq - 2


def test_derivatives_match_finite_differences():
    tr = ShootingTranscription(_test_problem(), n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    z = tr.initial_point(tr.problem.default_guess(final_time=2.0))
    z = z + 0.05 * jax.random.normal(jax.random.PRNGKey(0), z.shape)
    lam = jax.random.normal(jax.random.PRNGKey(1), (tr.n_eq,))
    mu = jnp.abs(jax.random.normal(jax.random.PRNGKey(2), (tr.n_ineq,)))
    der = eqx.filter_jit(tr.derivatives)
    val = eqx.filter_jit(tr.evaluate)
    f, gf, c, jc, g, jg, hess = der(z, lam, mu)
    f0, c0, g0 = val(z)
    np.testing.assert_allclose([f], [f0], rtol=1e-12)
    np.testing.assert_allclose(c, c0, atol=1e-12)
    np.testing.assert_allclose(g, g0, atol=1e-12)
    assert all(bool(jnp.all(jnp.isfinite(a))) for a in (gf, jc, jg, hess))
    # the first rows of g are the user path constraints at t = 0: the checks below cover them
    assert float(jnp.max(jnp.abs(jg[2]))) > 1e-3  # sin(u)^2 (1 + 0.2 t) - 0.9 at t = 0: in control node 0
    eps = 1e-6
    for seed in range(3):
        d = jax.random.normal(jax.random.PRNGKey(10 + seed), z.shape)
        fp, cp, gp = val(z + eps * d)
        fm, cm, gm = val(z - eps * d)
        np.testing.assert_allclose(gf @ d, (fp - fm) / (2 * eps), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(jc @ d, (cp - cm) / (2 * eps), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(jg @ d, (gp - gm) / (2 * eps), rtol=1e-6, atol=1e-7)

        def grad_l(zz):
            _, gfz, _, jcz, _, jgz, _ = der(zz, lam, mu)
            return gfz + jcz.T @ lam + jgz.T @ mu

        np.testing.assert_allclose(hess @ d, (grad_l(z + eps * d) - grad_l(z - eps * d)) / (2 * eps), rtol=1e-5, atol=1e-6)


def test_problem_functions_are_traced_once_per_solver_program():
    """The vector field and the path constraints enter the whole solver program (values at the
    start, in the line search and the second-order correction, the derivative passes, the dense
    trajectory, the shape queries) through one trace each."""
    calls = collections.Counter()

    def counted(name, fn):
        def wrapped(*args):
            calls[name] += 1
            return fn(*args)

        return wrapped

    base = _test_problem()
    prob = eqx.tree_at(lambda p: (p.dynamics, p.path_constraints), base,
                       (counted("dynamics", base.dynamics), counted("path", base.path_constraints)))
    tr = ShootingTranscription(prob, n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    z0 = tr.initial_point(prob.default_guess(final_time=2.0))
    dyn, static = eqx.partition(tr, eqx.is_array)
    calls.clear()
    jax.jit(solver_program(static, SolverOptions())).trace(dyn, z0, None, None)
    assert calls == {"dynamics": 1, "path": 1}


def _di_dynamics(t, x, u, p):
    return jnp.stack([x[1], u[0]])


def _di_cost(t, x, u, p):
    return u[0] ** 2


def _double_integrator(x_final: float):
    # module-level functions: problems of one structure must share their functions (hashed by identity)
    return OptimalControlProblem(
        states=(Variable("x"), Variable("v")),
        controls=(Variable("u", 10.0),),
        dynamics=_di_dynamics,
        initial_state=jnp.zeros(2),
        final_state=jnp.array([x_final, 0.0]),
        final_fixed=(0, 1),
        final_time=Variable("t_f", lower=1.0, upper=1.0),
        lagrange=_di_cost,
    )


def test_batched_double_integrator_reaches_the_analytic_optimum():
    # min integral u^2 from rest to x_f at rest in 1 s: u = x_f (6 - 12 t), cost 12 x_f^2 (the cubic
    # spline holds the linear control exactly and Tsit5 integrates the polynomials exactly)
    sols = solve_ocp_batch([_double_integrator(1.0), _double_integrator(2.0)], n_segments=2, intervals_per_segment=2,
                           steps_per_interval=2)
    for sol, xf in zip(sols, (1.0, 2.0)):
        assert sol.converged, sol.message
        np.testing.assert_allclose(sol.objective, 12.0 * xf**2, rtol=1e-6)
        np.testing.assert_allclose(sol.final_state, [xf, 0.0], atol=1e-6)
        t = sol.trajectory["time"].ravel()
        np.testing.assert_allclose(sol.trajectory["controls"][..., 0].ravel(), xf * (6.0 - 12.0 * t), atol=1e-4)


@pytest.mark.slow
def test_unreachable_target_is_reported_infeasible():
    # |u| <= 1 reaches at most x = 1/4 from rest to rest in 1 s (bang-bang), so x_f = 1 is
    # infeasible: the restoration phase ends at a stationary point of the violation, reported as
    # "infeasible" with that (finite) least-infeasible point
    prob = OptimalControlProblem(
        states=(Variable("x"), Variable("v")), controls=(Variable("u", 1.0, -1.0, 1.0),), dynamics=_di_dynamics,
        initial_state=jnp.zeros(2), final_state=jnp.array([1.0, 0.0]), final_fixed=(0, 1),
        final_time=Variable("t_f", lower=1.0, upper=1.0), lagrange=_di_cost,
    )
    sol = solve_ocp(prob, n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    assert not sol.converged and sol.status == "infeasible", sol.message
    assert "infeasible" in sol.message and "\n" not in sol.message
    assert np.all(np.isfinite(sol.z)) and np.isfinite(sol.max_constraint_violation)
    assert sol.max_constraint_violation > 0.1


def test_input_errors():
    base = dict(states=(Variable("x"),), controls=(Variable("u"),), dynamics=lambda t, x, u, p: u,
                initial_state=jnp.zeros(1), final_state=jnp.ones(1))
    with pytest.raises(PrahvInputError, match="initial_state"):
        OptimalControlProblem(**{**base, "initial_state": jnp.zeros(2)})
    with pytest.raises(PrahvInputError, match="final_fixed"):
        OptimalControlProblem(**base, final_fixed=(3,))
    with pytest.raises(PrahvInputError, match="scale"):
        OptimalControlProblem(**{**base, "states": (Variable("x", 0.0),)})
    with pytest.raises(PrahvInputError, match="lower bound"):
        OptimalControlProblem(**{**base, "controls": (Variable("u", 1.0, 2.0, 1.0),)})
    with pytest.raises(PrahvInputError, match="final_time"):
        OptimalControlProblem(**base, final_time=Variable("t_f", 1.0, 0.0, math.inf))
    with pytest.raises(PrahvInputError, match="structure"):
        solve_ocp_batch([_double_integrator(1.0), OptimalControlProblem(**base)], n_segments=1)
    with pytest.raises(PrahvInputError, match="n_segments"):
        solve_ocp_batch([_double_integrator(1.0)], n_segments=0)


def _capped_double_integrator(at_start: bool):
    """The double integrator of `_double_integrator(1.0)` with the user path constraint u <= 4: the
    unconstrained optimum u = 6 - 12 t exceeds it from t = 0 to 1/6 s."""
    return dataclasses.replace(_double_integrator(1.0), path_constraints=_di_control_cap, path_at_initial_time=at_start)


def _di_control_cap(t, x, u, p):
    return jnp.stack([u[0] - 4.0])


def test_user_path_constraint_holds_at_the_initial_time():
    # the control at t = 0 (control node 0) is where the optimum pushes hardest against the cap; on
    # the step points alone (tau > 0, the grid before issue 16's mend) it is free there and exceeds it
    kw = dict(n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    sol = solve_ocp(_capped_double_integrator(True), **kw)
    assert sol.converged, sol.message
    u = np.asarray(sol.trajectory["controls"][..., 0])
    assert u[0, 0] <= 4.0 + 1e-6  # the solver's constraint tolerance (scale 1)
    assert u[0, 0] > 4.0 - 1e-3  # ... and the cap is active there
    assert np.max(np.asarray(sol.trajectory["path"])) <= 1e-6  # the whole dense grid, t = 0 included
    free = solve_ocp(_capped_double_integrator(False), **kw)
    assert free.converged, free.message
    assert free.trajectory["controls"][0, 0, 0] > 4.0 + 0.1


def _di_control_band(t, x, u, p):
    return jnp.stack([u[0] - 4.0, -u[0] - 4.0])


def test_user_path_constraint_holds_at_the_final_time():
    # to x_f = 0.8 the unconstrained optimum u = 4.8 - 9.6 t leaves the band |u| <= 4 at both ends
    # (feasible: rest to rest in 1 s, |u| <= 4 reaches 1); the floor meets it hardest at t_f = 1 s.
    # With the floor row selected at t_f (and the cap at t = 0) it holds there, left out it does not
    kw = dict(n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    base = dataclasses.replace(_double_integrator(0.8), path_constraints=_di_control_band, path_at_initial_time=(0,))
    sol = solve_ocp(dataclasses.replace(base, path_at_final_time=(1,)), **kw)
    assert sol.converged, sol.message
    u = np.asarray(sol.trajectory["controls"][..., 0])
    assert u[-1, -1] >= -4.0 - 1e-6  # the solver's constraint tolerance (scale 1)
    assert u[-1, -1] < -4.0 + 1e-3  # ... and the floor is active there
    assert np.max(np.asarray(sol.trajectory["path"])) <= 1e-6  # the whole dense grid, both ends included
    free = solve_ocp(dataclasses.replace(base, path_at_final_time=False), **kw)
    assert free.converged, free.message
    assert free.trajectory["controls"][-1, -1, 0] < -4.0 - 0.1


def test_path_at_initial_time_input_errors():
    base = dict(states=(Variable("x"),), controls=(Variable("u"),), dynamics=lambda t, x, u, p: u,
                initial_state=jnp.zeros(1), final_state=jnp.ones(1), path_constraints=lambda t, x, u, p: u - 1.0)
    for bad in ([0], (0, 0), (-1,), (True,)):
        with pytest.raises(PrahvInputError, match="path_at_initial_time"):
            OptimalControlProblem(**base, path_at_initial_time=bad)
        with pytest.raises(PrahvInputError, match="path_at_final_time"):
            OptimalControlProblem(**base, path_at_final_time=bad)
    with pytest.raises(PrahvInputError, match="below the 1 path constraints"):
        ShootingTranscription(OptimalControlProblem(**base, path_at_initial_time=(1,)), n_segments=1).n_ineq
    with pytest.raises(PrahvInputError, match="path_at_final_time: indices must be below"):
        tr = ShootingTranscription(OptimalControlProblem(**base, path_at_final_time=(1,)), n_segments=1)
        tr.evaluate(jnp.zeros(tr.n_variables))
