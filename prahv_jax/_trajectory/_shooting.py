"""Direct multiple shooting of any `OptimalControlProblem` with diffrax's Tsit5.

The same transcription as the glide's (`_transcription.py`), for any number of states, controls and
parameters: time is normalised, ``t = t_f tau``; the interval is split into ``n_segments`` equal
shooting segments, each integrated with fixed-step Tsit5 (diffrax's tableau, `tsit5_fixed_steps`)
(``steps_per_interval`` steps per control interval) and vmapped; every control is a natural cubic
spline through ``n_segments * intervals_per_segment + 1`` equally spaced nodes (linear in the
decision variables, C2 in time).

Decision vector (every entry divided by its `Variable.scale`)::

    z = [x_0 .. x_N  (N+1 nodes x n_x),  control nodes (n_u x n_nodes),  p (n_p),  t_f]

Constraints: continuity defects ``x_{k+1} - Phi_k(x_k)``, the fixed components of x_0 and x_N and
the nonlinear end conditions are equalities; the path constraints and the finite state and
control bounds hold at every integration step point inside each segment (a dense grid), the
control bounds also at the control nodes and the state bounds also at the shooting nodes (linear rows), the parameter and
t_f bounds on z. The dense grid starts at t = 0: each segment evaluates its constraints at its
start too (in the same vmapped kernels), and only the first segment's user path constraints
there enter the NLP (`OptimalControlProblem.path_at_initial_time`): the other starts are the previous
segments' ends, and the bounds at t = 0 are the node and control-node rows, so those rows would be
duplicate, linearly dependent active constraints. At t_f (the last step point) every dense row
holds, or only the user rows `OptimalControlProblem.path_at_final_time` selects. The Lagrange cost and
the reported integrals are extra quadrature states of the ODE.

Every nonlinear quantity comes from one per-segment function of a few local inputs ``w_k = A_k z``
(node state, t_f, p, the segment's control values and end spline moments) and one end function of
``(x_N, t_f, p)`` (Mayer cost, end conditions), so the Jacobian and the exact Lagrangian Hessian
are assembled from small blocks, ``H = sum_k A_k^T H_k A_k + B^T H_end B``. The per-segment
derivatives are those of the discrete flow (the same fixed Tsit5 steps): first-order tangents and
adjoints of the steps from the field's Jacobians at the saved stage states, and the
Lagrangian-weighted Hessians by the second-order adjoint identity (`segment_derivatives`); the end
function's by nested autodiff.

Building the solver program costs Python tracing and XLA compile time, so each of the problem's
pointwise functions (vector field, path constraints) is traced once per program: they and
`ShootingTranscription.evaluate` go through a nested, inlined `jax.jit` (`_traced_once`) whose
cached jaxpr every call site reuses (values at the start, in the line search and the second-order
correction, the dense trajectory, the derivative passes, the shape queries), and the controls and
their derivatives at the fixed stage and step times are constant matrices (`_input_maps`), not
spline evaluations differentiated per point.

Size (~770 lines): the layout, the segment integration with its sensitivities and the NLP assembly
are one transcription used only together. Its solve drivers, `solve_ocp` / `solve_ocp_batch`, are in
`_ocp_solve.py`.
"""

from __future__ import annotations

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._autodiff import value_and_jacobian, weighted_hessian
from .._custom_types import Array, Float
from .._errors import PrahvInputError
from ._fixed_step import stage_times, tsit5_adjoints, tsit5_fixed_steps, tsit5_tangents
from ._ocp import OCPGuess, OptimalControlProblem
from ._solver import NLPDerivatives
from ._spline import natural_spline_matrix, segment_moment_matrix, spline_basis, spline_eval


def _bound_rows(variables) -> list[tuple[int, float, float]]:
    """(index, sign, bound) of every finite bound: ``sign * (value - bound) <= 0``."""
    rows = []
    for i, v in enumerate(variables):
        if math.isfinite(v.lower):
            rows.append((i, -1.0, v.lower))
        if math.isfinite(v.upper):
            rows.append((i, 1.0, v.upper))
    return rows


@functools.partial(jax.jit, static_argnums=1, inline=True)
def _call(dynamic, static, x):
    return eqx.combine(dynamic, static)(x)


def _traced_once(fn, x: Float[Array, " d"]):
    """``fn(x)`` through a nested `jax.jit`: one Python trace per program of a function called at many places.

    The problem's vector field and path constraints are called at many places of one solver
    program (the integration of every values pass, the dense trajectory, the derivative passes,
    the shape queries), and `ShootingTranscription.evaluate` itself at several (the start's shape
    check and values, the line search, the second-order correction). Through this wrapper JAX's
    jit cache traces each once (keyed by the static part of ``fn``, here the bound transcription,
    and the argument shapes) and every call site reuses that jaxpr; the derivative passes
    transform it (jvp, transpose, vmap) instead of running the problem's Python again.

    ``inline=True``: the jaxpr is inlined where it is called, so the lowered program is the one
    without the wrapper (XLA inlines calls before optimising anyway). With an outlined
    ``evaluate`` (a private function called from the solver's loops) the StableHLO-to-HLO
    conversion lost the typed-FFI API version of every LAPACK custom call of the program ("No
    registered implementation for untyped custom call to lapack_dsyevd_ffi"; the custom calls
    had the same StableHLO attributes as when inlined) for the double integrator of
    tests/test_trajectory_ocp.py, whose inequality vector is empty, while the glide's program and
    the test problem with inequalities compiled; the cause inside XLA was not isolated.

    Args:
        fn: a function of one array (an `equinox` bound method: its arrays are traced inputs,
            the rest is the static cache key).
        x: its argument.

    Returns:
        ``fn(x)``.
    """
    dynamic, static = eqx.partition(fn, eqx.is_array)
    return _call(dynamic, static, x)


def _congruence_sum(t: Float[Array, "seg a d p"], w: Float[Array, "seg a d d"]) -> Float[Array, "seg p p"]:
    """``sum_a t_a^T w_a t_a`` per segment: small products, then one contraction over (a, d)
    (a three-operand einsum was 2x slower)."""
    m = jnp.einsum("sade,saeq->sadq", w, t).reshape(t.shape[0], -1, t.shape[-1])
    return jax.lax.dot_general(t.reshape(m.shape), m, (((1,), (1,)), ((0,), (0,))))


class ShootingTranscription(eqx.Module):
    """Multiple-shooting transcription of an `OptimalControlProblem` (sizes static).

    Attributes:
        problem: the problem.
        n_segments: shooting segments N.
        intervals_per_segment: control intervals per segment C (control nodes = N C + 1).
        steps_per_interval: Tsit5 steps per control interval (dense constraint points per segment
            = C x steps_per_interval).

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._trajectory._ocp import OptimalControlProblem, Variable
        >>> prob = OptimalControlProblem(states=(Variable("x"),), controls=(Variable("u"),),
        ...     dynamics=lambda t, x, u, p: u, initial_state=jnp.zeros(1), final_state=jnp.ones(1), final_fixed=(0,))
        >>> ShootingTranscription(prob, n_segments=2, intervals_per_segment=2).n_variables
        9
    """

    problem: OptimalControlProblem
    n_segments: int = eqx.field(static=True, default=10)
    intervals_per_segment: int = eqx.field(static=True, default=4)
    steps_per_interval: int = eqx.field(static=True, default=4)

    # ---- sizes and layout ------------------------------------------------------------------
    @property
    def n_x(self) -> int:
        """States per node."""
        return self.problem.n_states

    @property
    def n_u(self) -> int:
        """Controls."""
        return self.problem.n_controls

    @property
    def n_p(self) -> int:
        """Static parameters."""
        return self.problem.n_parameters

    @property
    def n_q(self) -> int:
        """Quadrature states: the Lagrange cost (if any) then the reported integrals."""
        return (self.problem.lagrange is not None) + self.problem.n_integrals

    @property
    def n_nodes(self) -> int:
        """Control nodes per control."""
        return self.n_segments * self.intervals_per_segment + 1

    @property
    def n_steps(self) -> int:
        """Integration steps (dense points) per segment."""
        return self.intervals_per_segment * self.steps_per_interval

    @property
    def n_variables(self) -> int:
        """Length of the decision vector."""
        return self.n_x * (self.n_segments + 1) + self.n_u * self.n_nodes + self.n_p + 1

    @property
    def n_local(self) -> int:
        """Per-segment local inputs: node state, t_f, p and C + 3 spline inputs per control."""
        return self.n_x + 1 + self.n_p + self.n_u * (self.intervals_per_segment + 3)

    @property
    def _state_rows(self):
        return _bound_rows(self.problem.states)

    @property
    def _control_rows(self):
        return _bound_rows(self.problem.controls)

    @property
    def n_path(self) -> int:
        """Dense constraints per point: user path constraints, finite state and control bounds.

        The shape of `_path_of_inputs` through `_traced_once`: JAX's trace cache then holds the one
        trace of the path constraints that every later call with these shapes reuses.
        """
        xi = jax.ShapeDtypeStruct((self._n_inputs,), jnp.result_type(float))
        return int(jax.eval_shape(self._path, xi).shape[0])

    @property
    def _n_user_path(self) -> int:
        """User path constraints per point: the dense rows less the state and control bounds."""
        return self.n_path - len(self._state_rows) - len(self._control_rows)

    @property
    def _initial_rows(self) -> tuple[int, ...]:
        """The user path constraints enforced at t = 0 (`OptimalControlProblem.initial_path_rows`)."""
        return self.problem.initial_path_rows(self._n_user_path)

    @property
    def _tf_fixed(self) -> bool:
        return self.problem.final_time.lower == self.problem.final_time.upper

    @property
    def _off_u(self) -> int:
        return self.n_x * (self.n_segments + 1)

    @property
    def _off_p(self) -> int:
        return self._off_u + self.n_u * self.n_nodes

    def split(self, z: Float[Array, " n"]):
        """Unpack scaled z into (nodes (N+1, n_x), control nodes (n_u, n_nodes), p (n_p,), t_f ())."""
        n_x, n_u = self.n_x, self.n_u
        nodes = z[: self._off_u].reshape(self.n_segments + 1, n_x)
        u = z[self._off_u : self._off_p].reshape(n_u, self.n_nodes)
        return nodes, u, z[self._off_p : self._off_p + self.n_p], z[-1]

    def pack(self, nodes, controls, parameters, tf) -> Float[Array, " n"]:
        """Inverse of `split` (scaled values); NumPy arrays in, a NumPy array out."""
        xp = np if all(isinstance(a, np.ndarray) for a in (nodes, controls, parameters, tf)) else jnp
        return xp.concatenate([xp.ravel(nodes), xp.ravel(controls), xp.ravel(parameters), xp.reshape(tf, (1,))])

    def local_maps(self) -> np.ndarray:
        """Fixed linear maps ``A_k`` (N, n_local, n) with ``w_k = A_k z``."""
        n, nl, c_, n_x = self.n_variables, self.n_local, self.intervals_per_segment, self.n_x
        spl = natural_spline_matrix(self.n_nodes)
        a = np.zeros((self.n_segments, nl, n))
        for k in range(self.n_segments):
            for j in range(n_x):
                a[k, j, n_x * k + j] = 1.0
            a[k, n_x, n - 1] = 1.0
            for j in range(self.n_p):
                a[k, n_x + 1 + j, self._off_p + j] = 1.0
            for j in range(self.n_u):
                base = n_x + 1 + self.n_p + j * (c_ + 3)
                off = self._off_u + j * self.n_nodes
                for i in range(c_ + 1):
                    a[k, base + i, off + k * c_ + i] = 1.0
                a[k, base + c_ + 1, off : off + self.n_nodes] = spl[k * c_]
                a[k, base + c_ + 2, off : off + self.n_nodes] = spl[(k + 1) * c_]
        return a

    def end_map(self) -> np.ndarray:
        """Selection B (n_x + 1 + n_p, n) of the end inputs ``[x_N, t_f, p]`` (scaled) from z."""
        n, n_x = self.n_variables, self.n_x
        b = np.zeros((n_x + 1 + self.n_p, n))
        for j in range(n_x):
            b[j, n_x * self.n_segments + j] = 1.0
        b[n_x, n - 1] = 1.0
        for j in range(self.n_p):
            b[n_x + 1 + j, self._off_p + j] = 1.0
        return b

    # ---- per-segment physics ---------------------------------------------------------------
    def _unpack_local(self, w):
        """SI node state, t_f, p and the controls' (values (n_u, C+1), moments (n_u, C+1)) from w."""
        p_ = self.problem
        n_x, c_ = self.n_x, self.intervals_per_segment
        x0 = w[:n_x] * jnp.asarray(p_.state_scale, w.dtype)
        tf = w[n_x] * p_.final_time.scale
        par = w[n_x + 1 : n_x + 1 + self.n_p] * jnp.asarray(p_.parameter_scale, w.dtype)
        spl = w[n_x + 1 + self.n_p :].reshape(self.n_u, c_ + 3)
        inner = spl @ jnp.asarray(segment_moment_matrix(c_), w.dtype).T
        vals = spl[:, : c_ + 1]
        moms = jnp.concatenate([spl[:, c_ + 1 : c_ + 2], inner, spl[:, c_ + 2 :]], axis=1)
        return x0, tf, par, vals, moms

    def _controls(self, vals, moms, tau):
        """Controls [SI] at normalised segment times tau, shape tau.shape + (n_u,)."""
        c_ = self.intervals_per_segment
        u = jax.vmap(lambda v, m: spline_eval(v, m, tau * c_), out_axes=-1)(vals, moms)
        return u * jnp.asarray(self.problem.control_scale, vals.dtype)

    def _time(self, k, tau, tf):
        return tf * (k + tau) / self.n_segments

    @property
    def _n_inputs(self) -> int:
        """Length of ``xi = [t, x, u, p]``, the arguments of the problem's pointwise functions."""
        return 1 + self.n_x + self.n_u + self.n_p

    def _input_maps(self, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The physical inputs at fixed normalised times of a segment as a linear map of its local inputs.

        At time tau of segment k, ``[t, x, u, p, t_f / N]`` (SI; the last entry is the time scale of
        the normalised field) is ``(Q_tau + k E) w + P y`` with the state y selected by P: time,
        the spline controls (`spline_basis` through `segment_moment_matrix`), the parameters and
        the time scale are linear in w with constant coefficients.

        Args:
            taus: normalised times in [0, 1] (any shape, NumPy).

        Returns:
            ``Q_tau`` (taus.shape + (d + 1, n_local)) and ``E`` (d + 1, n_local), NumPy.
        """
        p_ = self.problem
        n_x, n_u, n_p, c_ = self.n_x, self.n_u, self.n_p, self.intervals_per_segment
        taus = np.asarray(taus, float)
        flat = taus.ravel()
        d1 = self._n_inputs + 1
        s_tf = p_.final_time.scale / self.n_segments
        # the segment's local spline inputs -> [values (C + 1), moments (C + 1)] -> controls at tau
        to_knots = np.zeros((2 * (c_ + 1), c_ + 3))
        to_knots[: c_ + 1, : c_ + 1] = np.eye(c_ + 1)
        to_knots[c_ + 1, c_ + 1] = 1.0
        to_knots[c_ + 2 : 2 * c_ + 1] = segment_moment_matrix(c_)
        to_knots[2 * c_ + 1, c_ + 2] = 1.0
        basis = spline_basis(c_ + 1, flat * c_) @ to_knots  # (points, C + 3)
        q = np.zeros((flat.size, d1, self.n_local))
        q[:, 0, n_x] = s_tf * flat
        for j in range(n_u):
            base = n_x + 1 + n_p + j * (c_ + 3)
            q[:, 1 + n_x + j, base : base + c_ + 3] = p_.control_scale[j] * basis
        for j in range(n_p):
            q[:, 1 + n_x + n_u + j, n_x + 1 + j] = p_.parameter_scale[j]
        q[:, -1, n_x] = s_tf
        e = np.zeros((d1, self.n_local))
        e[0, n_x] = s_tf
        return q.reshape(taus.shape + (d1, self.n_local)), e

    def _point_inputs(self, k, w, taus: np.ndarray, x):
        """``xi = [t, x, u, p, t_f / N]`` (SI) at fixed normalised times of segment k, and its
        derivative ``Q`` in w at a fixed state (`_input_maps`).

        Args:
            k: segment index (float, may be traced). w: local inputs (n_local,) [scaled].
            taus: normalised times (NumPy). x: SI states there (taus.shape + (n_x,)).

        Returns:
            ``xi`` (taus.shape + (d + 1,)) and ``Q`` (taus.shape + (d + 1, n_local)).
        """
        q_tau, e = self._input_maps(taus)
        q = jnp.asarray(q_tau, w.dtype) + k * jnp.asarray(e, w.dtype)
        xi = jnp.einsum("...dl,l->...d", q, w)
        return jnp.concatenate([xi[..., :1], x, xi[..., 1 + self.n_x :]], axis=-1), q

    def _rates_of_inputs(self, xi):
        """d/dt of [x, quadratures] [SI / s] at ``xi = [t, x, u, p]`` (SI)."""
        p_ = self.problem
        t, x, u, par = self._split_inputs(xi)
        parts = [jnp.reshape(p_.dynamics(t, x, u, par), (self.n_x,))]
        if p_.lagrange is not None:
            parts.append(jnp.reshape(p_.lagrange(t, x, u, par), (1,)))
        if p_.integrals is not None:
            parts.append(jnp.reshape(p_.integrals(t, x, u, par), (-1,)))
        return jnp.concatenate(parts)

    def _path_of_inputs(self, xi):
        """Scaled dense constraint values (<= 0 feasible) at ``xi = [t, x, u, p]`` (SI), shape (n_path,):
        the user path constraints, then the finite state and control bounds."""
        p_ = self.problem
        t, x, u, par = self._split_inputs(xi)
        cols = []
        if p_.path_constraints is not None:
            g = jnp.reshape(p_.path_constraints(t, x, u, par), (-1,))
            cols.append(g / jnp.asarray(p_.path_scale, g.dtype))
        for rows, vec, variables in ((self._state_rows, x, p_.states), (self._control_rows, u, p_.controls)):
            if rows:
                idx = np.array([i for i, _, _ in rows])
                sgn = np.array([s for _, s, _ in rows])
                bnd = np.array([b for _, _, b in rows])
                sc = np.array([variables[i].scale for i in idx])
                cols.append(sgn * (vec[idx] - bnd) / sc)
        if not cols:
            return jnp.zeros((0,), xi.dtype)
        return jnp.concatenate(cols)

    def _split_inputs(self, xi):
        n_x, n_u = self.n_x, self.n_u
        return xi[0], xi[1 : 1 + n_x], xi[1 + n_x : 1 + n_x + n_u], xi[1 + n_x + n_u :]

    def _rates(self, xi):
        """`_rates_of_inputs` through `_traced_once` (one trace shared by every call site)."""
        return _traced_once(self._rates_of_inputs, xi)

    def _path(self, xi):
        """`_path_of_inputs` through `_traced_once` (one trace shared by every call site)."""
        return _traced_once(self._path_of_inputs, xi)

    def path_values(self, t, x, u, par):
        """Scaled dense constraint values (<= 0 feasible) at one point, shape (n_path,)."""
        dt = jnp.result_type(t, x, u, par)
        xi = jnp.concatenate([jnp.reshape(jnp.asarray(t, dt), (1,)), jnp.asarray(x, dt), jnp.asarray(u, dt), jnp.asarray(par, dt)])
        return self._path(xi)

    def _taus(self, include_start: bool) -> np.ndarray:
        """Normalised times of the fixed steps in a segment, optionally with 0."""
        return np.arange(0 if include_start else 1, self.n_steps + 1) / self.n_steps

    def _fixed_steps(self, field, y0, *, include_start: bool, save_stages: bool = False):
        """The fixed Tsit5 steps of ``field`` over one normalised segment (`tsit5_fixed_steps`)."""
        return tsit5_fixed_steps(field, y0, self.n_steps, include_start=include_start, save_stages=save_stages)

    def _segment_field(self, k, w):
        """The normalised segment vector field ``tau, y -> dy/dtau`` for local inputs w."""
        _, tf, par, vals, moms = self._unpack_local(w)
        scale = tf / self.n_segments

        def field(tau, y, args):
            u = self._controls(vals, moms, tau)
            xi = jnp.concatenate([jnp.reshape(self._time(k, tau, tf), (1,)), y[: self.n_x], u, par])
            return scale * self._rates(xi)

        return field

    def _y0(self, w):
        x0 = w[: self.n_x] * jnp.asarray(self.problem.state_scale, w.dtype)
        return jnp.concatenate([x0, jnp.zeros(self.n_q, w.dtype)])

    def _out_scale(self, dtype):
        """Scales of the end state and quadratures among the segment outputs."""
        p_ = self.problem
        return jnp.asarray(np.concatenate([p_.state_scale, np.full(self.n_q, p_.objective_scale)]), dtype)

    def segment(self, k, w: Float[Array, " n_local"]) -> Float[Array, " n_out"]:
        """Outputs of segment k by plain integration: scaled end state and quadratures, then the
        dense constraints at the segment's start and its step points (flattened)."""
        ys = self._fixed_steps(self._segment_field(k, w), self._y0(w), include_start=True)
        xi = self._point_inputs(k, w, self._taus(True), ys[:, : self.n_x])[0]
        g = jax.vmap(self._path)(xi[:, :-1])
        return jnp.concatenate([ys[-1] / self._out_scale(ys.dtype), jnp.ravel(g)])

    def segment_derivatives(self, w: Float[Array, "seg n_local"], weights: Float[Array, "seg n_out"]):
        """Outputs of every segment, their Jacobians in the local inputs, and the Hessians of the weighted outputs.

        The exact derivatives of the discrete flow (the fixed Tsit5 steps), in five passes of which
        only the plain integration and two linear sweeps run step after step:

        1. the plain integration, saving the stage states (`tsit5_fixed_steps` with ``save_stages``);
        2. at all stage states at once (one batched call, not inside the step loop) the value and
           Jacobian of the field in its few arguments ``xi = [t, x, u, p]`` (forward mode,
           `value_and_jacobian`; the normalised field is ``s rates(xi)`` with the time scale
           ``s = t_f / N``, differentiated by hand), and likewise of the path constraints at the
           segment's start and step points; the arguments are linear in the state and the local inputs
           (``xi' = P Y' + Q``: a selection of the state, the spline controls, time and scale);
        3. the first-order tangents of the steps from those Jacobians (`tsit5_tangents`, linear
           algebra only): the output Jacobians;
        4. the adjoints of ``weights . outputs`` through the same linearisation (`tsit5_adjoints`);
        5. the Hessian of ``weights . outputs`` by the second-order adjoint identity: every
           nonlinear evaluation contributes the congruence of its input tangents with its
           adjoint-weighted Hessian, ``H = sum_stages xi'^T (kbar . d2f) xi' + sum_points xi'^T
           (weights . d2g) xi'`` (everything else in the flow is linear), each weighted Hessian by
           forward over reverse mode at all points at once (`weighted_hessian`).

        This replaced the forward propagation of second-order sensitivities (an (n_y, p, p) tensor
        per segment carried through every Runge-Kutta stage, whose memory traffic dominated: 11-12
        ms per evaluation of the glide's derivatives against 3.5 ms now, benchmarks/README.md).

        Args:
            w: local inputs of every segment (seg, n_local) [scaled].
            weights: weight of every output of `segment` (seg, n_out) [-] (the Lagrangian's
                multipliers of the outputs).

        Returns:
            ``(outs, jac, hess)`` of shapes ``(seg, n_out)``, ``(seg, n_out, n_local)`` and
            ``(seg, n_local, n_local)`` (the Hessian of ``weights[k] . outs[k]`` in ``w[k]``).
        """
        p_ = self.problem
        nl, n_seg, n_x, n_y, n_st = self.n_local, self.n_segments, self.n_x, self.n_x + self.n_q, self.n_steps
        dtype = w.dtype
        ks = jnp.arange(n_seg, dtype=dtype)
        out_scale = self._out_scale(dtype)
        # 1. plain integration with its stage states
        ys, stages = jax.vmap(lambda k, wk: self._fixed_steps(self._segment_field(k, wk), self._y0(wk), include_start=False,
                                                              save_stages=True))(ks, w)  # (seg, N, n_y), (seg, N, S, n_y)
        stage_tau = (np.arange(n_st)[:, None] + stage_times()[None, :]) / n_st  # (N, S)
        # xi and its derivative Q in w at a fixed state (constant maps, `_input_maps`)
        xi_s, q_s = jax.vmap(self._point_inputs, in_axes=(0, 0, None, 0))(ks, w, stage_tau, stages[..., :n_x])  # (seg, N, S, d), (.., d, nl)
        # the path constraints at the start (the node state, linear in w) and the step points
        ys_g = jnp.concatenate([jax.vmap(self._y0)(w)[:, None], ys], axis=1)  # (seg, N + 1, n_y)
        xi_g, q_g = jax.vmap(self._point_inputs, in_axes=(0, 0, None, 0))(ks, w, self._taus(True), ys_g[..., :n_x])
        xi_g, q_g = xi_g[..., :-1], q_g[..., :-1, :]  # the path constraints take [t, x, u, p]
        # 2. batched Jacobians of the field and the path constraints in their arguments; the
        # normalised field is s * rates(xi') with the time scale s = t_f / N the last argument
        xs = xi_s.reshape(-1, xi_s.shape[-1])
        rf, jr = jax.vmap(lambda x: value_and_jacobian(self._rates, x))(xs[:, :-1])
        jf = jnp.concatenate([xs[:, -1, None, None] * jr, rf[:, :, None]], axis=-1)
        jf = jf.reshape(xi_s.shape[:-1] + jf.shape[1:])  # (seg, N, S, n_y, d)
        g, jg = jax.vmap(lambda x: value_and_jacobian(self._path, x))(xi_g.reshape(-1, xi_g.shape[-1]))
        g = g.reshape(xi_g.shape[:-1] + g.shape[1:])  # (seg, N + 1, n_path)
        jg = jg.reshape(xi_g.shape[:-1] + jg.shape[1:])  # (seg, N + 1, n_path, d_g)
        n_pt = g.shape[-1]  # explicit sizes below: n_path may be 0
        # the state enters xi at rows 1 .. n_x: d xi / d y = P (a selection)
        sel = slice(1, 1 + n_x)
        jf_y = jnp.concatenate([jf[..., sel], jnp.zeros(jf.shape[:-1] + (n_y - n_x,), dtype)], axis=-1)  # (seg, N, S, n_y, n_y)
        forcing = jnp.einsum("...od,...dl->...ol", jf, q_s)
        # 3. first-order tangents
        y1_0 = np.zeros((n_y, nl))
        y1_0[np.arange(n_x), np.arange(n_x)] = p_.state_scale
        y1_0 = jnp.asarray(y1_0, dtype)  # a constant, not a scatter
        y1_stage, y1_step = jax.vmap(tsit5_tangents, in_axes=(0, 0, None))(jf_y, forcing, y1_0)
        y1_g = jnp.concatenate([jnp.broadcast_to(y1_0, (n_seg, 1) + y1_0.shape), y1_step], axis=1)  # with the start's
        # xi' at the stages (seg, N, S, d, nl) and at the start and step points (seg, N + 1, d_g, nl);
        # concatenations, not `.at[].add` (a scatter kernel each)
        t_s = jnp.concatenate([q_s[..., :1, :], q_s[..., sel, :] + y1_stage[..., :n_x, :], q_s[..., 1 + n_x :, :]], axis=-2)
        t_g = jnp.concatenate([q_g[..., :1, :], q_g[..., sel, :] + y1_g[..., :n_x, :], q_g[..., 1 + n_x :, :]], axis=-2)
        jac_g = jnp.einsum("...cd,...dl->...cl", jg, t_g)  # (seg, N + 1, n_path, nl)
        outs = jnp.concatenate([ys[:, -1] / out_scale, g.reshape(n_seg, (n_st + 1) * n_pt)], axis=1)
        jac = jnp.concatenate([y1_step[:, -1] / out_scale[:, None], jac_g.reshape(n_seg, (n_st + 1) * n_pt, nl)], axis=1)
        # 4. adjoints of weights . outs (the start's constraints do not depend on the flow)
        w_end = weights[:, :n_y] / out_scale
        w_g = weights[:, n_y:].reshape(n_seg, n_st + 1, n_pt)
        d_x = jnp.einsum("snc,sncx->snx", w_g[:, 1:], jg[:, 1:, :, sel])
        direct = jnp.concatenate([jnp.concatenate([d_x[:, :-1], d_x[:, -1:] + w_end[:, None, :n_x]], axis=1),
                                  jnp.concatenate([jnp.zeros((n_seg, n_st - 1, n_y - n_x), dtype), w_end[:, None, n_x:]], axis=1)],
                                 axis=-1)
        kbar = jax.vmap(tsit5_adjoints)(jf_y, direct)  # (seg, N, S, n_y)
        # 5. Hessian of the weighted outputs: the adjoint-weighted Hessians of every nonlinear evaluation,
        # for the field [[s H, grad], [grad^T, 0]] from the weighted Hessian H and gradient of rates(xi')
        kb = kbar.reshape(-1, n_y)
        hr = jax.vmap(lambda x, c: weighted_hessian(self._rates, x, c))(xs[:, :-1], kb)
        gr = jnp.einsum("ko,kod->kd", kb, jr)
        wf = jnp.concatenate([jnp.concatenate([xs[:, -1, None, None] * hr, gr[:, :, None]], axis=2),
                              jnp.concatenate([gr, jnp.zeros_like(gr[:, :1])], axis=1)[:, None, :]], axis=1)
        wg = jax.vmap(lambda x, c: weighted_hessian(self._path, x, c))(xi_g.reshape(-1, xi_g.shape[-1]),
                                                                       w_g.reshape(n_seg * (n_st + 1), n_pt))
        hess = _congruence_sum(t_s.reshape((n_seg, -1) + t_s.shape[-2:]), wf.reshape((n_seg, -1) + wf.shape[-2:]))
        hess = hess + _congruence_sum(t_g.reshape((n_seg, -1) + t_g.shape[-2:]), wg.reshape((n_seg, -1) + wg.shape[-2:]))
        return outs, jac, 0.5 * (hess + jnp.swapaxes(hess, 1, 2))

    # ---- end function --------------------------------------------------------------------
    def end_values(self, e: Float[Array, " n_end"]) -> Float[Array, " 1+n_psi"]:
        """[scaled Mayer cost, end conditions] of the scaled end inputs e = [x_N, t_f, p]."""
        p_ = self.problem
        n_x = self.n_x
        xf = e[:n_x] * jnp.asarray(p_.state_scale, e.dtype)
        tf = e[n_x] * p_.final_time.scale
        par = e[n_x + 1 :] * jnp.asarray(p_.parameter_scale, e.dtype)
        phi = jnp.zeros((1,), e.dtype) if p_.mayer is None else jnp.reshape(p_.mayer(tf, xf, par), (1,)) / p_.objective_scale
        psi = jnp.zeros((0,), e.dtype) if p_.final_constraints is None else jnp.reshape(p_.final_constraints(tf, xf, par), (-1,))
        return jnp.concatenate([phi, psi])

    # ---- NLP pieces ----------------------------------------------------------------------
    def _mask(self) -> np.ndarray:
        """(N, n_steps * n_path): 1 where a dense constraint applies."""
        m = np.ones((self.n_segments, self.n_steps, self.n_path))
        if self.problem.path_at_final_time is not True:  # only the selected user rows at t_f
            m[-1, -1, :] = 0.0
            m[-1, -1, list(self.problem.final_path_rows(self._n_user_path))] = 1.0
        return m.reshape(self.n_segments, -1)

    def _linear_parts(self):
        """Linear equality rows (E z - e) and inequality rows (G z - g): E, G, g NumPy, e a JAX array
        (the boundary values may be traced)."""
        p_ = self.problem
        n, n_x, N = self.n_variables, self.n_x, self.n_segments
        e_rows, e_rhs = [], []
        x0 = jnp.asarray(p_.initial_state)
        xf = jnp.asarray(p_.final_state)
        for i in p_.fixed_initial:
            r = np.zeros(n)
            r[i] = 1.0
            e_rows.append(r)
            e_rhs.append(x0[i] / p_.states[i].scale)
        for i in p_.final_fixed:
            r = np.zeros(n)
            r[n_x * N + i] = 1.0
            e_rows.append(r)
            e_rhs.append(xf[i] / p_.states[i].scale)
        tfv = p_.final_time
        if self._tf_fixed:
            r = np.zeros(n)
            r[-1] = 1.0
            e_rows.append(r)
            e_rhs.append(jnp.asarray(tfv.lower / tfv.scale))
        g_rows, g_rhs = [], []
        for k, j, sgn, b in self._node_state_rows():
            r = np.zeros(n)
            r[n_x * k + j] = sgn
            g_rows.append(r)
            g_rhs.append(sgn * b / p_.states[j].scale)
        for j, sgn, b in self._control_rows:
            for i in range(self.n_nodes):
                r = np.zeros(n)
                r[self._off_u + j * self.n_nodes + i] = sgn
                g_rows.append(r)
                g_rhs.append(sgn * b / p_.controls[j].scale)
        for j, sgn, b in _bound_rows(p_.parameters):
            r = np.zeros(n)
            r[self._off_p + j] = sgn
            g_rows.append(r)
            g_rhs.append(sgn * b / p_.parameters[j].scale)
        if not self._tf_fixed:
            for sgn, b in ((-1.0, tfv.lower), (1.0, tfv.upper)):
                r = np.zeros(n)
                r[-1] = sgn
                g_rows.append(r)
                g_rhs.append(sgn * b / tfv.scale)
        e_m = np.array(e_rows).reshape(len(e_rows), n)
        g_m = np.array(g_rows).reshape(len(g_rows), n)
        dt = jnp.result_type(float)
        e_v = jnp.stack([jnp.asarray(v, dt) for v in e_rhs]) if e_rhs else jnp.zeros((0,), dt)
        return e_m, e_v, g_m, np.array(g_rhs)

    def _node_state_rows(self) -> list[tuple[int, int, float, float]]:
        """(node, state, sign, bound) of the state bounds at the shooting nodes (not where the state is fixed)."""
        p_ = self.problem
        rows = []
        for k in range(self.n_segments + 1):
            fixed = set(p_.fixed_initial if k == 0 else ()) | set(p_.final_fixed if k == self.n_segments else ())
            rows += [(k, j, sgn, b) for j, sgn, b in self._state_rows if j not in fixed]
        return rows

    @property
    def n_eq(self) -> int:
        """Equality constraints: continuity, fixed end states, fixed t_f, end conditions."""
        p_ = self.problem
        return self.n_x * self.n_segments + len(p_.fixed_initial) + len(p_.final_fixed) + int(self._tf_fixed) + p_.n_final_constraints

    @property
    def n_ineq(self) -> int:
        """Inequality constraints: dense constraints (t = 0, then the step points), node state and control bounds,
        parameter and t_f bounds."""
        p_ = self.problem
        return (
            len(self._initial_rows)
            + self.n_segments * self.n_steps * self.n_path
            + len(self._node_state_rows())
            + len(self._control_rows) * self.n_nodes
            + len(_bound_rows(p_.parameters))
            + (0 if self._tf_fixed else 2)
        )

    def _assemble(self, z, outs, ends):
        nodes = self.split(z)[0]
        e_m, e_v, g_m, g_v = self._linear_parts()
        n_x = self.n_x
        f = ends[0]
        if self.problem.lagrange is not None:
            f = f + jnp.sum(outs[:, n_x])
        cont = (nodes[1:] - outs[:, :n_x]).ravel()
        c = jnp.concatenate([cont, jnp.asarray(e_m) @ z - e_v, ends[1:]])
        mask = jnp.asarray(self._mask())
        d0 = n_x + self.n_q + self.n_path
        dense = jnp.where(mask > 0, outs[:, d0:], -1.0).ravel()
        g = jnp.concatenate([self._initial_selection(outs.dtype) @ outs[0, n_x + self.n_q : d0], dense,
                             jnp.asarray(g_m) @ z - jnp.asarray(g_v)])
        return f, c, g

    def _initial_selection(self, dtype):
        """(n_0, n_path) 0/1 rows picking the path constraints enforced at t = 0 from the first segment's start
        (a constant matrix product, not a gather)."""
        rows = self._initial_rows
        sel = np.zeros((len(rows), self.n_path))
        sel[np.arange(len(rows)), list(rows)] = 1.0
        return jnp.asarray(sel, dtype)

    def evaluate(self, z: Float[Array, " n"]):
        """Objective, equality and inequality values ``(f, c, g)`` at z (scaled), traced once per
        program however many times the solver calls it (`_traced_once`)."""
        return _traced_once(self._values, z)

    def _values(self, z):
        w = jnp.einsum("kln,n->kl", jnp.asarray(self.local_maps()), z)
        outs = jax.vmap(self.segment)(jnp.arange(self.n_segments, dtype=z.dtype), w)
        ends = self.end_values(jnp.asarray(self.end_map()) @ z)
        return self._assemble(z, outs, ends)

    def derivatives(self, z, lam, mu):
        """Values, gradients, Jacobians and the exact Lagrangian Hessian at (z, lambda, mu).

        Returns:
            The `NLPDerivatives` ``(f, grad_f, c, J_c, g, J_g, H)`` with ``L = f + lam.c + mu.g``.
        """
        a = jnp.asarray(self.local_maps())
        b = jnp.asarray(self.end_map())
        n, n_seg, n_x, n_q = self.n_variables, self.n_segments, self.n_x, self.n_q
        ns = self.n_steps * self.n_path
        w = jnp.einsum("kln,n->kl", a, z)
        n_cont = n_x * n_seg
        e_m, _, g_m, _ = self._linear_parts()
        n_lin = e_m.shape[0]
        # per-segment output weights y_k = dL/do_k
        mask = jnp.asarray(self._mask())
        # one concatenation, not a chain of `.at[].set` (each a scatter kernel of its own)
        y_q = np.zeros((n_seg, n_q))
        if self.problem.lagrange is not None:
            y_q[:, 0] = 1.0
        sel0 = self._initial_selection(z.dtype)
        n0 = sel0.shape[0]
        first = np.zeros((n_seg, 1))
        first[0] = 1.0
        y = jnp.concatenate([-lam[:n_cont].reshape(n_seg, n_x), jnp.asarray(y_q, z.dtype),
                             jnp.asarray(first, z.dtype) * (mu[:n0] @ sel0)[None, :],
                             mu[n0 : n0 + n_seg * ns].reshape(n_seg, ns) * mask], axis=1)
        outs, jac_w, h_w = self.segment_derivatives(w, y)
        e = b @ z
        ends = self.end_values(e)
        jac_e = jax.jacfwd(self.end_values)(e)
        f, c, g = self._assemble(z, outs, ends)
        lam_end = jnp.concatenate([jnp.ones((1,), z.dtype), lam[n_cont + n_lin :]])
        h_e = jax.hessian(lambda ee: lam_end @ self.end_values(ee))(e)
        hess = jnp.einsum("kln,klm,kmp->np", a, h_w, a) + b.T @ (0.5 * (h_e + h_e.T)) @ b
        jz = jnp.einsum("kol,kln->kon", jac_w, a)  # (N, n_out, n)
        grad_f = jac_e[0] @ b
        if self.problem.lagrange is not None:
            grad_f = grad_f + jnp.sum(jz[:, n_x, :], axis=0)
        sel = np.zeros((n_seg, n_x, n))
        for k in range(n_seg):
            for j in range(n_x):
                sel[k, j, n_x * (k + 1) + j] = 1.0
        jc_cont = (jnp.asarray(sel) - jz[:, :n_x, :]).reshape(n_cont, n)
        jc = jnp.concatenate([jc_cont, jnp.asarray(e_m), jac_e[1:] @ b])
        d0 = n_x + n_q + self.n_path
        jg_d = (jz[:, d0:, :] * mask[:, :, None]).reshape(n_seg * ns, n)
        jg = jnp.concatenate([sel0 @ jz[0, n_x + n_q : d0], jg_d, jnp.asarray(g_m)])
        return NLPDerivatives(f, grad_f, c, jc, g, jg, hess)

    # ---- guesses and trajectories ----------------------------------------------------------
    def initial_point(self, guess: OCPGuess) -> Float[Array, " n"]:
        """Scaled decision vector interpolated (linearly) from a guess trajectory."""
        p_ = self.problem
        tg = np.asarray(guess.time, float)
        if tg.ndim != 1 or tg.size < 2 or np.any(np.diff(tg) <= 0):
            raise PrahvInputError("guess.time must be increasing with at least two samples [s]")
        xs = np.asarray(guess.states, float).reshape(tg.size, self.n_x)
        us = np.asarray(guess.controls, float).reshape(tg.size, self.n_u)
        tf = float(guess.final_time)
        s_nodes = np.linspace(0.0, 1.0, self.n_segments + 1) * tf
        s_ctrl = np.linspace(0.0, 1.0, self.n_nodes) * tf
        nodes = np.stack([np.interp(s_nodes, tg, xs[:, j]) for j in range(self.n_x)], -1) / p_.state_scale
        ctrl = np.stack([np.interp(s_ctrl, tg, us[:, j]) for j in range(self.n_u)], 0) / p_.control_scale[:, None]
        par = np.zeros(self.n_p) if guess.parameters is None else np.asarray(guess.parameters, float).reshape(self.n_p)
        par = par / (p_.parameter_scale if self.n_p else 1.0)
        # packed on the host, moved once: eager jnp operations would each compile a program
        return jax.device_put(self.pack(nodes, ctrl, par, np.asarray(tf / p_.final_time.scale)))

    def trajectory(self, z: Float[Array, " n"]) -> dict:
        """Dense trajectory of z (SI): ``time`` (N, n_steps+1) [s], ``states`` (N, n_steps+1, n_x),
        ``controls`` (N, n_steps+1, n_u), ``integrals`` (N, n_steps+1, n_q) accumulated from t = 0
        (the Lagrange cost first, unscaled), ``path`` (N, n_steps+1, n_path) scaled constraint
        values, the node values, ``parameters`` and ``final_time`` [s]."""
        p_ = self.problem
        nodes, ctrl, par_s, tf_s = self.split(z)
        tf = tf_s * p_.final_time.scale
        par = par_s * jnp.asarray(p_.parameter_scale, z.dtype)
        w = jnp.einsum("kln,n->kl", jnp.asarray(self.local_maps()), z)
        ts = self._taus(True)
        ks = jnp.arange(self.n_segments, dtype=z.dtype)

        def one(k, wk):
            ys = self._fixed_steps(self._segment_field(k, wk), self._y0(wk), include_start=True)
            return ys, self._point_inputs(k, wk, ts, ys[:, : self.n_x])[0][:, :-1]

        ys, xi = jax.vmap(one)(ks, w)
        tt = (ks[:, None] + ts[None, :]) * tf / self.n_segments
        q = ys[:, :, self.n_x :]
        offs = jnp.concatenate([jnp.zeros((1, self.n_q), z.dtype), jnp.cumsum(q[:, -1], axis=0)[:-1]])
        xs = ys[:, :, : self.n_x]
        us = xi[..., 1 + self.n_x : 1 + self.n_x + self.n_u]
        path = jax.vmap(jax.vmap(self._path))(xi)
        return {
            "time": tt,
            "states": xs,
            "controls": us,
            "integrals": q + offs[:, None, :],
            "path": path,
            "node_time": jnp.arange(self.n_segments + 1) * tf / self.n_segments,
            "node_states": nodes * jnp.asarray(p_.state_scale, z.dtype),
            "control_node_time": jnp.linspace(0.0, 1.0, self.n_nodes) * tf,
            "control_nodes": ctrl * jnp.asarray(p_.control_scale, z.dtype)[:, None],
            "parameters": par,
            "final_time": tf,
        }
