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
t_f bounds on z. The Lagrange cost and
the reported integrals are extra quadrature states of the ODE.

Every nonlinear quantity comes from one per-segment function of a few local inputs ``w_k = A_k z``
(node state, t_f, p, the segment's control values and end spline moments) and one end function of
``(x_N, t_f, p)`` (Mayer cost, end conditions), so the Jacobian and the exact Lagrangian Hessian
are assembled from small blocks, ``H = sum_k A_k^T H_k A_k + B^T H_end B``. The per-segment
derivatives come from forward sensitivity integration (first- and second-order variational
equations on the same fixed Tsit5 steps, the exact derivative of the discrete flow); the end
function's by nested autodiff.

Size (~590 lines): the layout, the segment integration with its sensitivities and the NLP assembly
are one transcription used only together. Its solve drivers, `solve_ocp` / `solve_ocp_batch`, are in
`_ocp_solve.py`.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._autodiff import second_order_chain
from .._custom_types import Array, Float
from .._errors import PrahvInputError
from ._fixed_step import tsit5_fixed_steps
from ._ocp import OCPGuess, OptimalControlProblem
from ._solver import NLPDerivatives
from ._spline import natural_spline_matrix, segment_moment_matrix, spline_eval


def _bound_rows(variables) -> list[tuple[int, float, float]]:
    """(index, sign, bound) of every finite bound: ``sign * (value - bound) <= 0``."""
    rows = []
    for i, v in enumerate(variables):
        if math.isfinite(v.lower):
            rows.append((i, -1.0, v.lower))
        if math.isfinite(v.upper):
            rows.append((i, 1.0, v.upper))
    return rows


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
        """Dense constraints per point: user path constraints, finite state and control bounds."""
        return self.problem.n_path + len(self._state_rows) + len(self._control_rows)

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

    def _rates(self, t, y, u, par):
        """d/dt of [x, quadratures] [SI / s]."""
        p_ = self.problem
        x = y[: self.n_x]
        parts = [jnp.reshape(p_.dynamics(t, x, u, par), (self.n_x,))]
        if p_.lagrange is not None:
            parts.append(jnp.reshape(p_.lagrange(t, x, u, par), (1,)))
        if p_.integrals is not None:
            parts.append(jnp.reshape(p_.integrals(t, x, u, par), (-1,)))
        return jnp.concatenate(parts)

    def path_values(self, t, x, u, par):
        """Scaled dense constraint values (<= 0 feasible) at one point, shape (n_path,)."""
        p_ = self.problem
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
            return jnp.zeros((0,), x.dtype)
        return jnp.concatenate(cols)

    def _taus(self, include_start: bool) -> np.ndarray:
        """Normalised times of the fixed steps in a segment, optionally with 0."""
        return np.arange(0 if include_start else 1, self.n_steps + 1) / self.n_steps

    def _fixed_steps(self, field, y0, *, include_start: bool):
        """The fixed Tsit5 steps of ``field`` over one normalised segment (`tsit5_fixed_steps`)."""
        return tsit5_fixed_steps(field, y0, self.n_steps, include_start=include_start)

    def _segment_field(self, k, w):
        """The normalised segment vector field ``tau, y -> dy/dtau`` for local inputs w."""
        x0, tf, par, vals, moms = self._unpack_local(w)
        scale = tf / self.n_segments

        def field(tau, y, args):
            u = self._controls(vals, moms, tau)
            return scale * self._rates(self._time(k, tau, tf), y, u, par)

        return field

    def _y0(self, w):
        x0 = w[: self.n_x] * jnp.asarray(self.problem.state_scale, w.dtype)
        return jnp.concatenate([x0, jnp.zeros(self.n_q, w.dtype)])

    def _outputs(self, k, w, ys, ts):
        """Segment outputs from its saved states ys (n_steps, n_x + n_q): scaled end state and
        quadratures, then the dense constraints (flattened)."""
        p_ = self.problem
        _, tf, par, vals, moms = self._unpack_local(w)
        u = self._controls(vals, moms, jnp.asarray(ts))
        t = self._time(k, jnp.asarray(ts), tf)
        g = jax.vmap(lambda tt, y, uu: self.path_values(tt, y[: self.n_x], uu, par))(t, ys, u)
        scale = np.concatenate([p_.state_scale, np.full(self.n_q, p_.objective_scale)])
        end = ys[-1] / jnp.asarray(scale, ys.dtype)
        return jnp.concatenate([end, jnp.ravel(g)])

    def segment(self, k, w: Float[Array, " n_local"]) -> Float[Array, " n_out"]:
        """Outputs of segment k (see `_outputs`) by plain integration."""
        ys = self._fixed_steps(self._segment_field(k, w), self._y0(w), include_start=False)
        return self._outputs(k, w, ys, self._taus(False))

    def _physical_inputs(self, k, tau, y, w):
        """``[t, x, u, p]`` (SI, the arguments of the problem's functions) at normalised time tau of
        segment k, and the time scale ``t_f / N`` of the normalised field."""
        _, tf, par, vals, moms = self._unpack_local(w)
        u = self._controls(vals, moms, tau)
        return jnp.concatenate([jnp.reshape(self._time(k, tau, tf), (1,)), y[: self.n_x], u, par, jnp.reshape(tf / self.n_segments, (1,))])

    def _split_inputs(self, xi):
        n_x, n_u = self.n_x, self.n_u
        return xi[0], xi[1 : 1 + n_x], xi[1 + n_x : 1 + n_x + n_u], xi[1 + n_x + n_u :]

    def segment_taylor(self, w: Float[Array, "seg n_local"]):
        """Outputs of every segment with their exact first and second derivatives in the local inputs.

        Forward sensitivity integration: the state is carried with its first- and second-order
        sensitivities on the same fixed Tsit5 steps (the exact derivatives of the discrete flow).
        The problem's functions (vector field, path constraints) are differentiated in their own
        few arguments ``[t, x, u, p]`` once per evaluation and chained with the Taylor coefficients
        of those arguments (`second_order_chain`); the arguments themselves (state, spline controls,
        time) are linear maps of the state and the local inputs.

        Returns:
            ``(outs, jac, d2)`` of shapes ``(seg, n_out)``, ``(seg, n_out, n_local)`` and
            ``(seg, n_out, n_local, n_local)``.
        """
        nl, n_seg, n_y = self.n_local, self.n_segments, self.n_x + self.n_q
        eye = jnp.eye(nl, dtype=w.dtype)
        ks = jnp.arange(n_seg, dtype=w.dtype)

        def inputs_taylor(k, tau, yk, y1k, y2k, wk):
            # [t, x, u, p, t_f / N] is linear in (y, w) (x a selection, the spline controls linear in
            # their nodes, t and the scale linear in t_f): its first-order coefficients by one jvp per
            # local input, its second-order ones are the state's own
            xi, xi1 = jax.vmap(lambda dy, dw: jax.jvp(lambda y_, w_: self._physical_inputs(k, tau, y_, w_), (yk, wk), (dy, dw)),
                               in_axes=(1, 0), out_axes=(None, 1))(y1k, eye)
            n_rest = xi.shape[0] - 1 - self.n_x
            xi2 = jnp.concatenate([jnp.zeros((1, nl, nl), wk.dtype), y2k[: self.n_x], jnp.zeros((n_rest, nl, nl), wk.dtype)])
            return xi, xi1, xi2

        def rates(xi):
            t, x, u, par = self._split_inputs(xi)
            return self._rates(t, x, u, par)

        def seg_field(tau, k, yk, y1k, y2k, wk):
            xi, xi1, xi2 = inputs_taylor(k, tau, yk, y1k, y2k, wk)
            r, r1, r2 = second_order_chain(rates, xi[:-1], xi1[:-1], xi2[:-1])
            s, s1, s2 = xi[-1], xi1[-1], xi2[-1]  # the time scale t_f / N (product rule below)
            f1 = r[:, None] * s1[None, :] + s * r1
            f2 = (r[:, None, None] * s2[None] + r1[:, :, None] * s1[None, None, :] + s1[None, :, None] * r1[:, None, :]
                  + s * r2)
            return s * r, f1, f2

        def field(tau, state, args):
            y, y1, y2 = state
            return jax.vmap(seg_field, in_axes=(None, 0, 0, 0, 0, 0))(tau, ks, y, y1, y2, w)

        p_ = self.problem
        sx = jnp.asarray(p_.state_scale, w.dtype)
        y0 = jax.vmap(self._y0)(w)
        y1_0 = jnp.zeros((n_seg, n_y, nl), w.dtype).at[:, jnp.arange(self.n_x), jnp.arange(self.n_x)].set(sx)
        y2_0 = jnp.zeros((n_seg, n_y, nl, nl), w.dtype)
        ts = jnp.asarray(self._taus(False), w.dtype)
        states = self._fixed_steps(field, (y0, y1_0, y2_0), include_start=False)
        ys, y1s, y2s = (jnp.moveaxis(a, 0, 1) for a in states)  # (seg, step, ...)
        out_scale = jnp.asarray(np.concatenate([p_.state_scale, np.full(self.n_q, p_.objective_scale)]), w.dtype)

        def path(xi):
            t, x, u, par = self._split_inputs(xi)
            return self.path_values(t, x, u, par)

        def point(k, tau, yj, y1j, y2j, wk):
            xi, xi1, xi2 = inputs_taylor(k, tau, yj, y1j, y2j, wk)
            return second_order_chain(path, xi[:-1], xi1[:-1], xi2[:-1])

        def seg_out(k, ysk, y1sk, y2sk, wk):
            g, g1, g2 = jax.vmap(point, in_axes=(None, 0, 0, 0, 0, None))(k, ts, ysk, y1sk, y2sk, wk)
            end = (ysk[-1] / out_scale, y1sk[-1] / out_scale[:, None], y2sk[-1] / out_scale[:, None, None])
            return (jnp.concatenate([end[0], g.reshape(-1)]), jnp.concatenate([end[1], g1.reshape(-1, nl)]),
                    jnp.concatenate([end[2], g2.reshape(-1, nl, nl)]))

        return jax.vmap(seg_out)(ks, ys, y1s, y2s, w)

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
        if not self.problem.path_at_final_time:
            m[-1, -1, :] = 0.0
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
        """Inequality constraints: dense constraints, node state and control bounds, parameter and t_f bounds."""
        p_ = self.problem
        return (
            self.n_segments * self.n_steps * self.n_path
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
        dense = jnp.where(mask > 0, outs[:, n_x + self.n_q :], -1.0).ravel()
        g = jnp.concatenate([dense, jnp.asarray(g_m) @ z - jnp.asarray(g_v)])
        return f, c, g

    def evaluate(self, z: Float[Array, " n"]):
        """Objective, equality and inequality values ``(f, c, g)`` at z (scaled)."""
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
        outs, jac_w, d2_w = self.segment_taylor(w)
        e = b @ z
        ends = self.end_values(e)
        jac_e = jax.jacfwd(self.end_values)(e)
        f, c, g = self._assemble(z, outs, ends)
        n_cont = n_x * n_seg
        e_m, _, g_m, _ = self._linear_parts()
        n_lin = e_m.shape[0]
        # per-segment output weights y_k = dL/do_k
        mask = jnp.asarray(self._mask())
        y = jnp.zeros((n_seg, n_x + n_q + ns), z.dtype)
        y = y.at[:, :n_x].set(-lam[:n_cont].reshape(n_seg, n_x))
        if self.problem.lagrange is not None:
            y = y.at[:, n_x].set(1.0)
        y = y.at[:, n_x + n_q :].set(mu[: n_seg * ns].reshape(n_seg, ns) * mask)
        h_w = jnp.einsum("ko,kolm->klm", y, d2_w)
        h_w = 0.5 * (h_w + jnp.swapaxes(h_w, 1, 2))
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
        jg_d = (jz[:, n_x + n_q :, :] * mask[:, :, None]).reshape(n_seg * ns, n)
        jg = jnp.concatenate([jg_d, jnp.asarray(g_m)])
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
            _, _, _, vals, moms = self._unpack_local(wk)
            return ys, self._controls(vals, moms, jnp.asarray(ts))

        ys, us = jax.vmap(one)(ks, w)
        tt = (ks[:, None] + ts[None, :]) * tf / self.n_segments
        q = ys[:, :, self.n_x :]
        offs = jnp.concatenate([jnp.zeros((1, self.n_q), z.dtype), jnp.cumsum(q[:, -1], axis=0)[:-1]])
        xs = ys[:, :, : self.n_x]
        path = jax.vmap(jax.vmap(lambda t1, x1, u1: self.path_values(t1, x1, u1, par)))(tt, xs, us)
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
