r"""Optimal-control problems as data, for any dynamics.

An `OptimalControlProblem` states, in SI units and radians,

.. math::
    \min_{x(\cdot), u(\cdot), p, t_f}\; \phi(t_f, x(t_f), p) + \int_0^{t_f} L(t, x, u, p)\,dt

subject to

* dynamics ``x' = f(t, x, u, p)`` on ``0 <= t <= t_f``;
* boundary conditions: chosen components of ``x(0)`` and ``x(t_f)`` fixed to given values
  (`initial_fixed`, `final_fixed`), plus optional nonlinear end conditions
  ``psi(t_f, x(t_f), p) = 0``;
* box bounds on states and controls (`Variable.lower` / `Variable.upper`) and general path
  constraints ``g(t, x, u, p) <= 0``, all enforced on the dense grid of the transcription, from
  ``t = 0`` (`path_at_initial_time`) to ``t_f`` (`path_at_final_time`);
* bounds on the static parameters ``p`` and on the free final time ``t_f``
  (``lower == upper`` fixes it).

Every function may be a plain Python function or an `equinox.Module` with ``__call__``: the arrays
such a Module holds (an aero model's coefficients, a heating limit) and the boundary values
`initial_state` / `final_state` are pytree leaves, so they are *inputs* of the compiled solver --
one compilation serves every problem with the same structure, and a family of problems (a
footprint) is solved as one batched (vmapped) call. Plain functions are hashed by identity.

The scales (`Variable.scale`, `final_time.scale`, `objective_scale`, `path_scale`) bring every
decision variable and constraint to order one for the solver; they do not change the problem.

The transcription (`prahv_jax._trajectory._shooting`) solves it by direct multiple shooting through
diffrax with the package's interior-point method; Table 3's 2-D glide (`glide_ocp`), Betts'
Space Shuttle re-entry (`shuttle_reentry_problem`) and the 3-D PRAHV glide are instances.

Example:
    >>> import jax.numpy as jnp
    >>> # double integrator: reach x = 1 at rest in t_f = 1 s with minimum integral of u^2
    >>> prob = OptimalControlProblem(
    ...     states=(Variable("x"), Variable("v")), controls=(Variable("u", lower=-10.0, upper=10.0),),
    ...     dynamics=lambda t, x, u, p: jnp.stack([x[1], u[0]]),
    ...     initial_state=jnp.zeros(2), final_state=jnp.array([1.0, 0.0]), final_fixed=(0, 1),
    ...     final_time=Variable("t_f", lower=1.0, upper=1.0), lagrange=lambda t, x, u, p: u[0] ** 2)
    >>> prob.n_states, prob.n_controls
    (2, 1)
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, Float
from .._errors import PrahvInputError


class Variable(NamedTuple):
    """One state, control, parameter or the final time (host floats, hashable).

    Attributes:
        name: label used in trajectories and messages.
        scale: typical magnitude [the variable's SI unit]; the solver works with value / scale.
        lower: lower bound [SI] (``-inf``: none).
        upper: upper bound [SI] (``inf``: none).

    Example:
        >>> Variable("h", scale=1e4, lower=0.0).upper
        inf
    """

    name: str
    scale: float = 1.0
    lower: float = -math.inf
    upper: float = math.inf


class OCPGuess(NamedTuple):
    """A starting trajectory, interpolated linearly onto the shooting nodes and control nodes.

    Attributes:
        time: sample times [s], increasing from 0 to ``final_time``, shape (m,).
        states: states at those times [SI], shape (m, n_x).
        controls: controls at those times [SI], shape (m, n_u).
        final_time: t_f guess [s].
        parameters: static parameters [SI], shape (n_p,), or None (the middle of their bounds, or 0).
    """

    time: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    final_time: float
    parameters: np.ndarray | None = None


def _finite_or(v: float, default: float) -> float:
    return v if math.isfinite(v) else default


class OptimalControlProblem(eqx.Module):
    """An optimal-control problem as data (see the module docstring for the maths).

    Attributes:
        states: the states x, in order (names, scales and box bounds [SI]).
        controls: the controls u (names, scales, bounds [SI]).
        dynamics: ``f(t, x, u, p) -> x'``: time t [s], states (n_x,), controls (n_u,) and
            parameters (n_p,) in SI; returns the state derivatives [SI / s], shape (n_x,).
        initial_state: x(0) [SI], shape (n_x,) (entries not in `initial_fixed` are only a guess).
        final_state: x(t_f) [SI], shape (n_x,) (entries not in `final_fixed` are only a guess).
        initial_fixed: indices of the states fixed at t = 0 (default: all).
        final_fixed: indices of the states fixed at t_f (default: none).
        final_time: the final time t_f [s] as a `Variable` (scale, bounds; equal bounds fix it).
        parameters: static decision parameters p (names, scales, bounds [SI]).
        lagrange: ``L(t, x, u, p) -> scalar`` running cost [objective unit / s], or None.
        mayer: ``phi(t_f, x_f, p) -> scalar`` end cost [objective unit], or None.
        path_constraints: ``g(t, x, u, p) -> (n_g,)``, feasible where <= 0 [SI], or None.
        path_scale: divisor of the path-constraint values (a float or one per constraint) [SI].
        final_constraints: ``psi(t_f, x_f, p) -> (n_psi,)``, feasible where = 0 (scaled to order
            one by the user) [-], or None.
        integrals: ``q(t, x, u, p) -> (n_q,)`` extra integrands reported along the trajectory
            (not constrained, not optimised) [SI / s], or None.
        objective_scale: divisor of the objective [objective unit].
        path_at_final_time: which path constraints ``g`` also hold at t_f: True (all, and the
            state and control bounds there), False (none) or their indices. Leave out one that
            depends on fixed final states alone: a bound met exactly by a fixed end state would
            make the constraints degenerate.
        path_at_initial_time: which path constraints ``g`` also hold at t = 0: True (all), False
            (none) or their indices. Leave out one that depends on the fixed initial states (and t)
            alone: at t = 0 it is a constant, and one active exactly there (a speed bound met by
            the initial speed) makes the constraints degenerate. The state and control bounds
            hold at t = 0 in any case (the node and control-node bounds).
        name: label (informational).

    The objective is *minimised*: maximise a quantity by returning its negative.
    """

    states: tuple[Variable, ...] = eqx.field(static=True)
    controls: tuple[Variable, ...] = eqx.field(static=True)
    dynamics: Callable
    initial_state: Float[Array, " n_x"]
    final_state: Float[Array, " n_x"]
    initial_fixed: tuple[int, ...] | None = eqx.field(static=True, default=None)
    final_fixed: tuple[int, ...] = eqx.field(static=True, default=())
    final_time: Variable = eqx.field(static=True, default=Variable("t_f", 100.0, 1.0, 1.0e4))
    parameters: tuple[Variable, ...] = eqx.field(static=True, default=())
    lagrange: Callable | None = None
    mayer: Callable | None = None
    path_constraints: Callable | None = None
    path_scale: float | tuple[float, ...] = eqx.field(static=True, default=1.0)
    final_constraints: Callable | None = None
    integrals: Callable | None = None
    objective_scale: float = eqx.field(static=True, default=1.0)
    path_at_final_time: bool | tuple[int, ...] = eqx.field(static=True, default=True)
    path_at_initial_time: bool | tuple[int, ...] = eqx.field(static=True, default=True)
    name: str = eqx.field(static=True, default="")

    def __check_init__(self):
        n_x = len(self.states)
        if n_x == 0 or len(self.controls) == 0:
            raise PrahvInputError("an optimal-control problem needs at least one state and one control")
        for what, arr in (("initial_state", self.initial_state), ("final_state", self.final_state)):
            if jnp.shape(arr)[-1:] != (n_x,):
                raise PrahvInputError(f"{what} must have {n_x} entries (one per state), got shape {jnp.shape(arr)}")
        for what, idx in (("initial_fixed", self.fixed_initial), ("final_fixed", self.final_fixed)):
            if any((not isinstance(i, (int, np.integer))) or i < 0 or i >= n_x for i in idx) or len(set(idx)) != len(idx):
                raise PrahvInputError(f"{what} must be distinct state indices in 0..{n_x - 1}, got {idx!r}")
        for v in (*self.states, *self.controls, *self.parameters, self.final_time):
            if not (v.scale > 0 and math.isfinite(v.scale)):
                raise PrahvInputError(f"variable {v.name!r}: scale must be finite and > 0, got {v.scale!r}")
            if not v.lower <= v.upper:
                raise PrahvInputError(f"variable {v.name!r}: lower bound {v.lower!r} exceeds upper bound {v.upper!r}")
        for what, rows in (("path_at_initial_time", self.path_at_initial_time), ("path_at_final_time", self.path_at_final_time)):
            if not isinstance(rows, bool) and (
                not isinstance(rows, tuple)
                or any((not isinstance(i, (int, np.integer))) or isinstance(i, bool) or i < 0 for i in rows) or len(set(rows)) != len(rows)
            ):
                raise PrahvInputError(f"{what} must be True, False or a tuple of distinct path-constraint indices, got {rows!r}")
        tf = self.final_time
        if not (math.isfinite(tf.lower) and math.isfinite(tf.upper) and tf.lower > 0):
            raise PrahvInputError(f"final_time needs finite bounds with lower > 0 s, got [{tf.lower}, {tf.upper}]")
        if not self.objective_scale > 0:
            raise PrahvInputError(f"objective_scale must be > 0, got {self.objective_scale!r}")

    # ---- sizes ---------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        """Number of states n_x."""
        return len(self.states)

    @property
    def n_controls(self) -> int:
        """Number of controls n_u."""
        return len(self.controls)

    @property
    def n_parameters(self) -> int:
        """Number of static parameters n_p."""
        return len(self.parameters)

    @property
    def fixed_initial(self) -> tuple[int, ...]:
        """Indices of the states fixed at t = 0."""
        return tuple(range(len(self.states))) if self.initial_fixed is None else tuple(self.initial_fixed)

    def _dummy(self):
        # shapes only (for eval_shape): no arrays, so no eager programs
        dt = jnp.result_type(float)
        return tuple(jax.ShapeDtypeStruct(shape, dt) for shape in ((), (self.n_states,), (self.n_controls,), (self.n_parameters,)))

    @property
    def n_path(self) -> int:
        """Number of user path constraints n_g (0 without `path_constraints`)."""
        if self.path_constraints is None:
            return 0
        return int(np.prod(jax.eval_shape(self.path_constraints, *self._dummy()).shape))

    def initial_path_rows(self, n_g: int) -> tuple[int, ...]:
        """Indices of the path constraints enforced at t = 0 (`path_at_initial_time`).

        Args:
            n_g: the number of path constraints (`n_path`; a caller that knows it from a trace of
                its own passes it, so the user's function is not traced again) [-].

        Raises:
            PrahvInputError: an index beyond the path constraints.
        """
        return _path_rows("path_at_initial_time", self.path_at_initial_time, n_g)

    def final_path_rows(self, n_g: int) -> tuple[int, ...]:
        """Indices of the path constraints enforced at t_f (`path_at_final_time`), as `initial_path_rows`.

        Args:
            n_g: the number of path constraints [-].

        Raises:
            PrahvInputError: an index beyond the path constraints.
        """
        return _path_rows("path_at_final_time", self.path_at_final_time, n_g)

    @property
    def n_integrals(self) -> int:
        """Number of extra reported integrals n_q."""
        if self.integrals is None:
            return 0
        return int(np.prod(jax.eval_shape(self.integrals, *self._dummy()).shape))

    @property
    def n_final_constraints(self) -> int:
        """Number of nonlinear end conditions n_psi."""
        if self.final_constraints is None:
            return 0
        t, x, _, p = self._dummy()
        return int(np.prod(jax.eval_shape(self.final_constraints, t, x, p).shape))

    # ---- scales and bounds as arrays -------------------------------------------------------
    @property
    def state_scale(self) -> np.ndarray:
        """State scales [SI], shape (n_x,)."""
        return np.array([v.scale for v in self.states])

    @property
    def control_scale(self) -> np.ndarray:
        """Control scales [SI], shape (n_u,)."""
        return np.array([v.scale for v in self.controls])

    @property
    def parameter_scale(self) -> np.ndarray:
        """Parameter scales [SI], shape (n_p,)."""
        return np.array([v.scale for v in self.parameters])

    def default_guess(self, *, final_time: float | None = None, samples: int = 2) -> OCPGuess:
        """A straight-line starting trajectory.

        States fixed at both ends go linearly from `initial_state` to `final_state`; the others go
        linearly between the given values too (which are guesses there). Controls sit at the middle
        of their bounds (or at 0, or at their one finite bound), parameters likewise.

        Args:
            final_time: t_f guess [s]; default the geometric mean of its bounds.
            samples: number of guess samples (>= 2).

        Returns:
            An `OCPGuess`.
        """
        tf = final_time if final_time is not None else math.sqrt(self.final_time.lower * self.final_time.upper)
        s = np.linspace(0.0, 1.0, max(samples, 2))
        x0, xf = np.asarray(self.initial_state, float), np.asarray(self.final_state, float)
        xs = x0[None, :] + s[:, None] * (xf - x0)[None, :]

        def mid(v: Variable) -> float:
            if math.isfinite(v.lower) and math.isfinite(v.upper):
                return 0.5 * (v.lower + v.upper)
            return min(max(0.0, v.lower), v.upper)

        us = np.tile(np.array([mid(v) for v in self.controls]), (s.size, 1))
        ps = np.array([mid(v) for v in self.parameters])
        return OCPGuess(time=s * tf, states=xs, controls=us, final_time=float(tf), parameters=ps)


def _path_rows(what: str, rows, n_g: int) -> tuple[int, ...]:
    """The path-constraint indices that `rows` (True, False or indices) selects out of n_g [-]."""
    if isinstance(rows, bool):
        return tuple(range(n_g)) if rows else ()
    if any(i >= n_g for i in rows):
        raise PrahvInputError(f"{what}: indices must be below the {n_g} path constraints, got {rows!r}")
    return tuple(int(i) for i in rows)
