"""`solve_ocp_queue`: the work queue of lanes over one compiled round program gives the one-call batch's
solutions (cold starts: the same iterates), and with continuation the same optima to the solver's tolerance."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax import PrahvInputError
from prahv_jax._trajectory._compile_cache import ProgramCache
from prahv_jax._trajectory._ocp_queue import solve_ocp_queue
from prahv_jax._trajectory._ocp_solve import solve_ocp_batch

from prahv_jax._trajectory._ocp import OptimalControlProblem, Variable
from tests.test_trajectory_ocp import _double_integrator, _test_problem

SIZES = dict(n_segments=3, intervals_per_segment=2, steps_per_interval=2)
G = 9.81  # [m/s^2]


def _brachistochrone_rates(t, x, u, p):
    """Bead on a wire under gravity: x' = v sin(theta), y' = v cos(theta) (y down), v' = g cos(theta) [SI]."""
    return jnp.stack([x[2] * jnp.sin(u[0]), x[2] * jnp.cos(u[0]), G * jnp.cos(u[0])])


def _final_time(tf, xf, p):
    """Mayer cost t_f [s]."""
    return tf


def _family():
    """Four minimum-time brachistochrones of one structure: from rest at the origin to (x_f, 0.5 m), x_f 1.0..1.3 m."""
    base = OptimalControlProblem(
        states=(Variable("x"), Variable("y"), Variable("v", 3.0)), controls=(Variable("theta", 1.0, 0.0, 3.1),),
        dynamics=_brachistochrone_rates, initial_state=jnp.zeros(3), final_state=jnp.array([1.0, 0.5, 0.0]),
        final_fixed=(0, 1), final_time=Variable("t_f", 0.5, 0.1, 3.0), mayer=_final_time)
    return [eqx.tree_at(lambda p: p.final_state, base, jnp.array([xf, 0.5, 0.0])) for xf in (1.0, 1.1, 1.2, 1.3)]


def test_queue_equals_the_batch_and_continuation_reaches_the_same_optima():
    probs = _family()
    batch = solve_ocp_batch(probs, **SIZES)
    programs, rounds = ProgramCache(), []
    # two lanes, two iterations per round: problems finish in different rounds and the queue swaps them in
    queue = solve_ocp_queue(probs, lanes=2, every=2, programs=programs, progress=rounds.append, **SIZES)
    cont = solve_ocp_queue(probs, lanes=2, every=2, continuation=True, sweep_back=1, programs=programs, **SIZES)
    assert len(programs) == 1  # one compiled program served both queues
    assert len(rounds) > 4 and rounds[-1]["solved"] == rounds[-1]["converged"] == 4
    for b, q, c in zip(batch, queue, cont):
        assert b.converged and q.converged and c.converged, (b.message, q.message, c.message)
        # cold starts: the batch's own iterates (up to rounding)
        assert q.iterations == b.iterations
        np.testing.assert_allclose(q.z, b.z, rtol=0, atol=1e-12)
        # warm starts from the neighbour: the same optimum to the solver's tolerances (1e-6 scaled);
        # the states at the nodes too (the control nodes are not compared: at t = 0 the bead is at
        # rest, where theta barely matters, and the first node differs by ~1e-3 within the tolerances)
        np.testing.assert_allclose(c.objective, b.objective, rtol=1e-6)
        n_states = 3 * (SIZES["n_segments"] + 1)
        np.testing.assert_allclose(c.z[:n_states], b.z[:n_states], rtol=0, atol=1e-4)
        np.testing.assert_allclose(c.final_time, b.final_time, rtol=1e-6)
    # the first problem starts cold (same iterates); the rest warm, in fewer iterations in all
    assert cont[0].iterations == batch[0].iterations
    assert sum(c.iterations for c in cont) < sum(b.iterations for b in batch)


def test_queue_input_errors():
    with pytest.raises(PrahvInputError, match="at least one"):
        solve_ocp_queue([])
    with pytest.raises(PrahvInputError, match="lanes"):
        solve_ocp_queue([_double_integrator(1.0)], lanes=0)
    with pytest.raises(PrahvInputError, match="every"):
        solve_ocp_queue([_double_integrator(1.0)], every=0)
    with pytest.raises(PrahvInputError, match="warm_barrier"):
        solve_ocp_queue([_double_integrator(1.0)], warm_barrier=-1.0)
    with pytest.raises(PrahvInputError, match="starts"):
        solve_ocp_queue([_double_integrator(1.0)], starts=[0])  # starts need continuation
    with pytest.raises(PrahvInputError, match="starts"):
        solve_ocp_queue([_double_integrator(1.0), _double_integrator(2.0)], lanes=1, continuation=True, starts=[0, 1])
    with pytest.raises(PrahvInputError, match="sweep_back"):
        solve_ocp_queue([_double_integrator(1.0)], sweep_back=-1)
    with pytest.raises(PrahvInputError, match="structure"):
        solve_ocp_queue([_double_integrator(1.0), _test_problem()])
