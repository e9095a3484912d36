"""Table 3's 2-D glide (paper Eq. 13) as an instance of the generic `OptimalControlProblem`.

States ``[h [m], v [m/s], gamma [rad]]``, control alpha [rad], the elevator from pitch trim at every
instant; the vector field, the heating law and the path constraints are the glide transcription's
own (`glide_rates`, `path_values` of `_glide_physics`), so there is one definition of each.
The objective (``path``: maximise integral v dt, ``range``: integral v cos gamma dt) is the Lagrange
cost; both integrals are reported (`OCPSolution.trajectory["integrals"]`: cost, path, range).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .. import units
from ._ocp import OCPGuess, OptimalControlProblem, Variable
from ._problem import Boundary, GlideProblem
from ._glide_physics import glide_rates, path_values
from ._scaling import ALPHA_SCALE, DIST_SCALE, H_SCALE, T_F_BOUNDS, T_SCALE, V_SCALE


class GlideDynamics(eqx.Module):
    """``f(t, x, u, p)`` of the 2-D glide: d/dt [h, v, gamma] [m/s, m/s^2, rad/s] at alpha = u[0] [rad]."""

    problem: GlideProblem

    def __call__(self, t, x, u, p):
        y = jnp.concatenate([x, jnp.zeros(2, x.dtype)])
        return glide_rates(self.problem, y, u[0])[:3]


class GlidePathConstraints(eqx.Module):
    """The glide's scaled path constraints (bounds on h, v, alpha; heating; elevator) [-]; the gamma bounds
    are `Variable` bounds of the state (at the nodes and on the dense grid)."""

    problem: GlideProblem

    def __call__(self, t, x, u, p):
        g = path_values(self.problem, x[0], x[1], x[2], u[0])
        return jnp.concatenate([g[:4], g[6:]])  # the gamma bounds (columns 4, 5) are the state's bounds


class GlideCost(eqx.Module):
    """Running cost [m/s]: -v (``path``) or -v cos(gamma) (``range``)."""

    objective: str = eqx.field(static=True)

    def __call__(self, t, x, u, p):
        v, gamma = x[1], x[2]
        return -v if self.objective == "path" else -v * jnp.cos(gamma)


def control_path_rows(problem: GlideProblem) -> tuple[int, ...]:
    """Indices of the rows of `GlidePathConstraints` that depend on alpha: the alpha bounds and the elevator limits.

    The path constraints that hold at t = 0 and at t_f (`OptimalControlProblem.path_at_initial_time`,
    `path_at_final_time`); the others (altitude, speed, Mach, heating) are functions of the fixed
    end altitudes and speeds alone there, constants that the boundary values meet (the initial Mach
    number is often the Mach bound exactly: an active constant row would make the constraints
    degenerate).

    Args:
        problem: the glide problem.

    Returns:
        The row indices [-].
    """
    n = 6 + (problem.q_max is not None) + 2 * (problem.elevator_limit is not None)
    return (4, 5) + ((n - 2, n - 1) if problem.elevator_limit is not None else ())


def _path_and_range(t, x, u, p):
    """Integrands of the reported path length and range [m/s]."""
    return jnp.stack([x[1], x[1] * jnp.cos(x[2])])


def array_boundary(problem: GlideProblem) -> GlideProblem:
    """The problem with its boundary values as 0-d arrays and no case name (program inputs).

    Args:
        problem: a `GlideProblem`.

    Returns:
        The same problem; every case with the same sizes and constraints then shares one program.
    """
    b = problem.boundary
    dtype = jnp.result_type(float)
    return eqx.tree_at(lambda p: p.boundary, problem, Boundary(*(jnp.asarray(x, dtype) for x in (b.h0, b.v0, b.hf, b.vf))))


def glide_ocp(problem: GlideProblem) -> OptimalControlProblem:
    """The glide problem as an `OptimalControlProblem` (same scales, bounds and constraints).

    The boundary values become arrays (program inputs), so every case with the same sizes and
    constraint set shares one compiled solver.

    Args:
        problem: a `GlideProblem` (see `glide_problem`).

    Returns:
        The problem; its trajectory integrals are [cost, path [m], range [m]].

    Example:
        >>> from prahv_jax import paper_model
        >>> from prahv_jax._trajectory._problem import glide_problem
        >>> glide_ocp(glide_problem(paper_model(), "B(30,10-5,5)")).n_states
        3
    """
    arr = array_boundary(problem)
    b = arr.boundary
    zero = jnp.zeros((), b.h0.dtype)
    return OptimalControlProblem(
        states=(Variable("h", H_SCALE), Variable("v", V_SCALE), Variable("gamma", 1.0, -0.5 * np.pi, 0.5 * np.pi)),
        controls=(Variable("alpha", ALPHA_SCALE),),
        dynamics=GlideDynamics(arr),
        initial_state=jnp.stack([b.h0, b.v0, zero]),
        final_state=jnp.stack([b.hf, b.vf, zero]),
        initial_fixed=(0, 1),
        final_fixed=(0, 1),
        final_time=Variable("t_f", T_SCALE, *T_F_BOUNDS),
        lagrange=GlideCost(problem.objective),
        path_constraints=GlidePathConstraints(arr),
        integrals=_path_and_range,
        objective_scale=DIST_SCALE,
        path_at_final_time=control_path_rows(problem),
        path_at_initial_time=control_path_rows(problem),
        name=problem.boundary.name,
    )


def glide_guess(problem: GlideProblem, *, tf: float | None = None, alpha_deg: float = 2.0) -> OCPGuess:
    """The glide's crude start as an `OCPGuess`.

    Args:
        problem: the glide problem.
        tf: final-time guess [s] (default: the altitude drop at a 3 deg slope at the mean speed / 4, >= 100 s).
        alpha_deg: constant alpha [deg].

    Returns:
        Straight lines in h and v, gamma = 0, constant alpha.

    Example:
        >>> from prahv_jax import paper_model
        >>> from prahv_jax._trajectory._problem import glide_problem
        >>> glide_guess(glide_problem(paper_model(), "B(30,10-5,5)")).final_time > 100
        True
    """
    b = problem.boundary
    if tf is None:
        vm = 0.5 * (b.v0 + b.vf)
        tf = max(100.0, 2.0 * abs(b.h0 - b.hf) / (vm * np.sin(3.0 * units.DEG)) / 4.0)
    s = np.array([0.0, 1.0])
    xs = np.stack([b.h0 + s * (b.hf - b.h0), b.v0 + s * (b.vf - b.v0), 0.0 * s], -1)
    return OCPGuess(time=s * tf, states=xs, controls=np.full((2, 1), alpha_deg * units.DEG), final_time=float(tf))
