"""Direct multiple shooting of the glide problem: the glide as one instance of the generic transcription.

The glide (paper Eq. 13) is the `OptimalControlProblem` built by `glide_ocp`; `Transcription` is
the `ShootingTranscription` of that problem (`_shooting.py`: diffrax multiple shooting, cubic-spline
controls, dense path constraints, tangent and adjoint derivatives of the discrete flow) with the glide's own names --
the decision vector and the per-segment local inputs have the same layout as before the generic
interface existed::

    z = [x_0 .. x_N  (N+1 nodes x [h / 10 km, v / (1 km/s), gamma [rad]]),
         alpha nodes / (10 deg),
         t_f / (100 s)]

Constraints: continuity defects and fixed h and v at both ends (equalities); the glide's path
constraints (altitude, speed, alpha bounds, optional heating and elevator limits) and the gamma
bounds at every integration step point inside each segment, the gamma bounds also at the nodes,
and bounds on t_f (inequalities). The objective is ``-integral v dt / 1000 km`` (``path``) or
``-integral v cos(gamma) dt / 1000 km`` (``range``), a quadrature state; the path length and the
range are reported quadratures too.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, Float
from ._glide_ocp import array_boundary, glide_guess, glide_ocp
from ._glide_physics import glide_elevator, glide_rates, nose_heating, path_values
from ._problem import GlideProblem
from ._shooting import ShootingTranscription


class Transcription(eqx.Module):
    """Multiple-shooting transcription of a `GlideProblem` (sizes static).

    Attributes:
        problem: the glide problem.
        n_segments: shooting segments N.
        intervals_per_segment: control intervals per segment C (alpha nodes = N C + 1).
        steps_per_interval: Tsit5 steps per control interval (dense constraint points per segment
            = C x steps_per_interval).

    Example:
        >>> from prahv_jax import paper_model
        >>> from prahv_jax._trajectory._problem import glide_problem
        >>> tr = Transcription(glide_problem(paper_model(), "B(30,10-5,5)"))
        >>> tr.n_variables
        75
    """

    problem: GlideProblem
    n_segments: int = eqx.field(static=True, default=10)
    intervals_per_segment: int = eqx.field(static=True, default=4)
    steps_per_interval: int = eqx.field(static=True, default=4)

    def with_array_boundary(self) -> "Transcription":
        """This transcription with its boundary values as arrays and no case name.

        Compiled programs then take the boundary values as inputs, so every case with the same
        sizes and constraint set shares one compilation.
        """
        return eqx.tree_at(lambda t: t.problem, self, array_boundary(self.problem))

    @property
    def shooting(self) -> ShootingTranscription:
        """The generic transcription of `glide_ocp` (problem) with these sizes."""
        return ShootingTranscription(glide_ocp(self.problem), n_segments=self.n_segments,
                                     intervals_per_segment=self.intervals_per_segment, steps_per_interval=self.steps_per_interval)

    # ---- sizes and layout ------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Alpha nodes."""
        return self.shooting.n_nodes

    @property
    def n_steps(self) -> int:
        """Integration steps per segment."""
        return self.shooting.n_steps

    @property
    def n_variables(self) -> int:
        """Length of the decision vector."""
        return self.shooting.n_variables

    @property
    def n_path(self) -> int:
        """Dense constraints per point: 8 bounds (h, v, gamma, alpha), heating, 2 elevator limits."""
        return self.shooting.n_path

    @property
    def n_local(self) -> int:
        """Per-segment local inputs: node state (3), t_f (1), the segment's C + 1 control values and
        the spline moments at its two ends."""
        return self.shooting.n_local

    def split(self, z: Float[Array, " n"]):
        """Unpack z into (nodes (N+1, 3) scaled, alpha nodes scaled, t_f scaled)."""
        nodes, u, _, tf = self.shooting.split(z)
        return nodes, u[0], tf

    def pack(self, nodes, alpha, tf) -> Float[Array, " n"]:
        """Inverse of `split`."""
        return self.shooting.pack(nodes, jnp.reshape(alpha, (1, -1)), jnp.zeros((0,)), tf)

    def local_maps(self) -> np.ndarray:
        """Fixed linear maps ``A_k`` (N, n_local, n) with ``w_k = A_k z``."""
        return self.shooting.local_maps()

    # ---- physics (`_glide_physics`) ----------------------------------------------------------
    def elevator(self, h, v, alpha):
        """Trim elevator [rad] at altitude [m], speed [m/s], alpha [rad]."""
        return glide_elevator(self.problem, h, v, alpha)

    def rates(self, y, alpha):
        """Time derivative of [h, v, gamma, path, range] (SI) at alpha [rad] with trimmed elevator."""
        return glide_rates(self.problem, y, alpha)

    def heating(self, h, v):
        """Eq. 10 nose heating [W/m^2] at altitude [m] and speed [m/s]."""
        return nose_heating(self.problem, h, v)

    def path_values(self, h, v, gamma, alpha):
        """Scaled path-constraint values (<= 0 feasible), stacked on the last axis."""
        return path_values(self.problem, h, v, gamma, alpha)

    # ---- NLP (the generic transcription) ------------------------------------------------------
    def segment(self, w: Float[Array, " n_local"]) -> Float[Array, " n_out"]:
        """Outputs of one segment: scaled end state (3), quadratures (cost, path, range) then the
        dense constraints, flattened (the glide is autonomous: any segment index)."""
        return self.shooting.segment(jnp.zeros((), w.dtype), w)

    def segment_derivatives(self, w: Float[Array, "seg n_local"], weights: Float[Array, "seg n_out"]):
        """Outputs of every segment, their Jacobians and the Hessians of the weighted outputs
        (`ShootingTranscription.segment_derivatives`)."""
        return self.shooting.segment_derivatives(w, weights)

    @property
    def n_eq(self) -> int:
        """Equality constraints: 3 N continuity + 4 boundary values."""
        return self.shooting.n_eq

    @property
    def n_ineq(self) -> int:
        """Inequality constraints: dense path constraints + node gamma bounds + t_f bounds."""
        return self.shooting.n_ineq

    def evaluate(self, z: Float[Array, " n"]):
        """Objective, equality and inequality values ``(f, c, g)`` at z (scaled)."""
        return self.shooting.evaluate(z)

    def derivatives(self, z, lam, mu):
        """Values, gradients, Jacobians and the exact Lagrangian Hessian at (z, lambda, mu).

        Returns:
            ``(f, grad_f, c, J_c, g, J_g, H)`` with ``L = f + lam.c + mu.g``.
        """
        return self.shooting.derivatives(z, lam, mu)

    # ---- initial guess and trajectories -----------------------------------------------------
    def initial_guess(self, *, tf: float | None = None, alpha_deg: float = 2.0) -> Float[Array, " n"]:
        """Crude start: straight lines in h and v between the boundary values, gamma = 0, constant alpha.

        Args:
            tf: final-time guess [s]; default the time to cover the altitude drop at a 3 deg slope
                at the mean speed, at least 100 s.
            alpha_deg: constant alpha [deg].
        """
        return self.shooting.initial_point(glide_guess(self.problem, tf=tf, alpha_deg=alpha_deg))

    def trajectory(self, z: Float[Array, " n"]) -> dict:
        """Dense trajectory of z: time [s], h [m], v [m/s], gamma [rad], alpha [rad], elevator [rad],
        heating [W/m^2], path [m], range [m] at every step point, plus node values."""
        t = self.shooting.trajectory(z)
        x, alpha = t["states"], t["controls"][..., 0]
        h, v = x[..., 0], x[..., 1]
        return {
            "time": t["time"],
            "altitude": h,
            "speed": v,
            "flight_path_angle": x[..., 2],
            "alpha": alpha,
            "elevator": self.elevator(h, v, alpha),
            "heating": self.heating(h, v),
            "path": t["integrals"][..., 1],
            "range": t["integrals"][..., 2],
            "node_time": t["node_time"],
            "node_altitude": t["node_states"][:, 0],
            "node_speed": t["node_states"][:, 1],
            "node_flight_path_angle": t["node_states"][:, 2],
            "alpha_node_time": t["control_node_time"],
            "alpha_nodes": t["control_nodes"][0],
            "final_time": t["final_time"],
        }
