"""3-D glide of PRAHV over a spherical, optionally rotating Earth; maximum down-range, cross-range, footprint.

States ``[h [m], lon [rad], lat [rad], v [m/s], gamma [rad], psi [rad]]`` (`spherical_point_mass_rates`),
controls alpha [rad] and bank [rad]; the elevator is the pitch trim (Cm = 0) at every instant and
the lift, drag, atmosphere and gravity are the vehicle's, exactly as in the 2-D glide
(`_glide_physics`). The path constraints are the 2-D glide's (altitude 0..60 km, v_f <= v <= Mach
10 locally, |alpha| <= 10 deg, optional heating / elevator limits); gamma in [-90, 90] deg;
|bank| <= `GLIDE_3D_BANK_LIMIT_DEG`. Start: h0, v0 of the case, on the equator at longitude 0,
heading ``heading0`` (default east); end: h_f, v_f; gamma free at both ends, t_f free.

Down-range and cross-range are the great-circle coordinates of the landing point relative to the
start and its heading (`great_circle_coordinates`) times the Earth radius. Problem ``k`` of a
footprint maximises the landing point's projection on the direction at heading offset
``delta_k`` from the initial heading,

    J_k = downrange cos(delta_k) + crossrange sin(delta_k)

(the support function of the reachable set: ``delta = 0`` is the maximum down-range, ``delta = 90
deg`` the maximum cross-range). The offsets are pytree leaves of the objective, so the whole family
is one batched call (`solve_ocp_batch`: one compilation, vmapped interior point).
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple, Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .. import units
from .._custom_types import Array, Float
from .._dynamics import trimmed_aero_forces
from .._dynamics_3d import great_circle_coordinates, spherical_point_mass_rates
from .._errors import PrahvInputError
from ._glide_ocp import array_boundary, control_path_rows, glide_guess
from ._glide_physics import path_values
from ._ocp import OCPGuess, OptimalControlProblem, Variable
from ._problem import GlideProblem
from ._scaling import ALPHA_SCALE, DIST_SCALE, H_SCALE, T_F_BOUNDS, T_SCALE, V_SCALE
from ._compile_cache import ProgramCache
from ._ocp_queue import solve_ocp_queue
from ._ocp_solve import OCPSolution, solve_ocp, solve_ocp_batch
from ._solver import SolverOptions

GLIDE_3D_BANK_LIMIT_DEG: float = 80.0
"""|bank| bound of the 3-D glide [deg] (chosen: the paper flies in a plane; 80 deg keeps lift up)."""
ANGLE_SCALE: float = 0.1
"""Scale of longitude and latitude [rad] (~640 km on the ground)."""


class Glide3DDynamics(eqx.Module):
    """``f(t, x, u, p)``: the 3-DOF rates of the trimmed vehicle, u = [alpha, bank] [rad]."""

    problem: GlideProblem
    rotation_rate: float = eqx.field(static=True, default=0.0)

    def __call__(self, t, x, u, p):
        veh = self.problem.vehicle
        h, v, alpha = x[0], x[3], u[0]
        v_safe = jnp.where(v > 1.0, v, 1.0)
        f, _ = trimmed_aero_forces(veh, h, v_safe, alpha, iterations=self.problem.trim_iterations)  # one atmosphere for trim and forces
        return spherical_point_mass_rates(x, f.lift / veh.mass, f.drag / veh.mass, u[1], f.g,
                                          planet_radius=c.EARTH_RADIUS_M, rotation_rate=self.rotation_rate)


class Glide3DPath(eqx.Module):
    """The 2-D glide's path constraints at the 3-D state (the gamma bounds are the state's) [-]."""

    problem: GlideProblem

    def __call__(self, t, x, u, p):
        g = path_values(self.problem, x[0], x[3], x[4], u[0])
        return jnp.concatenate([g[:4], g[6:]])


def landing_coordinates(x: Float[Array, "*b 6"], *, heading0: float | Float[Array, ""] = 0.5 * math.pi):
    """(down-range [m], cross-range [m]) of states x (start on the equator at longitude 0, heading ``heading0`` [rad])."""
    d, cr = great_circle_coordinates(x[..., 1], x[..., 2], heading0=heading0)
    return d * c.EARTH_RADIUS_M, cr * c.EARTH_RADIUS_M


class SupportObjective(eqx.Module):
    """Mayer cost ``-(downrange cos delta + crossrange sin delta)`` [m]; delta [rad] a leaf (batched)."""

    heading_offset: Float[Array, ""]
    heading0: Float[Array, ""]

    def __call__(self, tf, xf, p):
        d, cr = landing_coordinates(xf, heading0=self.heading0)
        return -(d * jnp.cos(self.heading_offset) + cr * jnp.sin(self.heading_offset))


def glide_3d_problem(
    problem: GlideProblem,
    *,
    heading_offset_deg: float = 0.0,
    heading0_deg: float = 90.0,
    rotating: bool = False,
) -> OptimalControlProblem:
    """The 3-D glide of a `GlideProblem` (its vehicle, case and limits) as an `OptimalControlProblem`.

    Args:
        problem: the 2-D glide problem (vehicle, boundary values, heating / elevator limits).
        heading_offset_deg: direction of the maximised landing-point projection relative to the
            initial heading [deg] (0: maximum down-range; 90: maximum cross-range to the left).
        heading0_deg: initial heading [deg] clockwise from north (90: east).
        rotating: include the Earth's rotation (`EARTH_ROTATION_RATE_RAD_S`).

    Returns:
        The problem (minimises minus the projection [m]).

    Raises:
        PrahvInputError: non-finite angles.

    Example:
        >>> from prahv_jax import paper_model
        >>> from prahv_jax._trajectory._problem import glide_problem
        >>> glide_3d_problem(glide_problem(paper_model(), "B(30,10-5,5)")).n_controls
        2
    """
    for name, val in (("heading_offset_deg", heading_offset_deg), ("heading0_deg", heading0_deg)):
        if not math.isfinite(float(val)):
            raise PrahvInputError(f"{name} must be finite [deg], got {val!r}")
    arr = array_boundary(problem)
    b = arr.boundary
    dt = b.h0.dtype
    psi0 = jnp.asarray(heading0_deg * units.DEG, dt)
    zero = jnp.zeros((), dt)
    bank = GLIDE_3D_BANK_LIMIT_DEG * units.DEG
    return OptimalControlProblem(
        states=(Variable("h", H_SCALE), Variable("lon", ANGLE_SCALE), Variable("lat", ANGLE_SCALE), Variable("v", V_SCALE),
                Variable("gamma", 1.0, -0.5 * math.pi, 0.5 * math.pi), Variable("psi", 1.0)),
        controls=(Variable("alpha", ALPHA_SCALE), Variable("bank", 1.0, -bank, bank)),
        dynamics=Glide3DDynamics(arr, rotation_rate=c.EARTH_ROTATION_RATE_RAD_S if rotating else 0.0),
        initial_state=jnp.stack([b.h0, zero, zero, b.v0, zero, psi0]),
        final_state=jnp.stack([b.hf, zero, zero, b.vf, zero, psi0]),
        initial_fixed=(0, 1, 2, 3, 5),
        final_fixed=(0, 3),
        final_time=Variable("t_f", T_SCALE, *T_F_BOUNDS),
        mayer=SupportObjective(jnp.asarray(heading_offset_deg * units.DEG, dt), psi0),
        path_constraints=Glide3DPath(arr),
        objective_scale=DIST_SCALE,
        path_at_final_time=control_path_rows(problem),
        path_at_initial_time=control_path_rows(problem),
        name=problem.boundary.name,
    )


def glide_3d_guess(problem: GlideProblem, *, heading_offset_deg: float = 0.0, heading0_deg: float = 90.0) -> OCPGuess:
    """Start of the 3-D glide from the 2-D glide's straight lines: flight along the initial heading at the
    mean speed, alpha 2 deg, a bank of 20 deg towards the maximised direction (none for offset 0).

    Args:
        problem: the glide problem.
        heading_offset_deg: heading offset of the objective [deg].
        heading0_deg: initial heading [deg].

    Returns:
        An `OCPGuess`.

    Example:
        >>> from prahv_jax import paper_model
        >>> from prahv_jax._trajectory._problem import glide_problem
        >>> glide_3d_guess(glide_problem(paper_model(), "B(30,10-5,5)")).states.shape
        (2, 6)
    """
    g2 = glide_guess(problem)
    tf = g2.final_time
    b = problem.boundary
    psi0 = heading0_deg * units.DEG
    ang = 0.5 * (b.v0 + b.vf) * tf / c.EARTH_RADIUS_M
    s = g2.time / tf
    lon = s * ang * math.sin(psi0)
    lat = s * ang * math.cos(psi0)
    xs = np.stack([g2.states[:, 0], lon, lat, g2.states[:, 1], g2.states[:, 2], np.full(s.shape, psi0)], -1)
    side = math.sin(heading_offset_deg * units.DEG)
    bank = -20.0 * units.DEG * side  # a positive offset is to the left: bank left (negative)
    us = np.stack([g2.controls[:, 0], np.full(s.shape, bank)], -1)
    return OCPGuess(time=g2.time, states=xs, controls=us, final_time=tf)


class FootprintPoint(NamedTuple):
    """One problem of a footprint (SI, host values).

    Attributes:
        heading_offset: offset of the maximised direction from the initial heading [rad].
        downrange: landing point's down-range [m]. crossrange: its cross-range [m] (left positive).
        final_time: t_f [s]. converged: the solve met its stopping criteria.
        solution: the `OCPSolution`.
    """

    heading_offset: float
    downrange: float
    crossrange: float
    final_time: float
    converged: bool
    solution: OCPSolution


def solve_footprint(
    problem: GlideProblem,
    heading_offsets_deg: Sequence[float],
    *,
    heading0_deg: float = 90.0,
    rotating: bool = False,
    n_segments: int = 10,
    intervals_per_segment: int = 2,
    steps_per_interval: int = 4,
    options: SolverOptions | None = None,
    programs: ProgramCache | None = None,
    method: str = "queue",
    lanes: int | None = 1,
    every: int = 5,
    sweep_back: int = 3,
    progress: Callable[[dict], None] | None = None,
) -> list[FootprintPoint]:
    """The footprint: one 3-D glide per heading offset, all solved by one compiled program.

    ``method="queue"`` (default): `solve_ocp_queue` with continuation over the offsets in
    increasing order -- the offset nearest 0 (the maximum down-range) starts cold, every other
    problem warm from the converged solution of its nearest offset, so a converged problem costs
    nothing more and most problems need only a few iterations; then back sweeps from both ends
    (``sweep_back``: their patience) re-solve problems from the other side's neighbour and keep
    the better optimum (the family has several local optima near some offsets). ``method="batch"``: `solve_ocp_batch`, every
    problem cold in one vmapped while loop (each costs as much as the slowest).

    Args:
        problem: the glide problem (vehicle, case, limits).
        heading_offsets_deg: offsets of the maximised direction [deg].
        heading0_deg: initial heading [deg].
        rotating: include the Earth's rotation.
        n_segments, intervals_per_segment, steps_per_interval: transcription sizes.
        options: interior-point options.
        programs: a `ProgramCache` (compiled programs reused across calls), or None.
        method: ``"queue"`` or ``"batch"`` (above).
        lanes, every, sweep_back, progress: of `solve_ocp_queue` (lanes: problems solved at once,
            default 1, None: the number of local devices; one lane walks the offsets in order
            from the cold start in the smallest steps -- with two lanes leapfrogging in steps of two offsets the continuation was
            measured to end on lesser optima, and two lanes sharded over two host devices wait on
            each other at every iteration, costly on a loaded machine; every: iterations per
            round [-]; progress: a function of a
            dict called after every round, its lanes' problems also given as
            ``heading_offset_deg`` [deg]) -- the queue only.

    Returns:
        One `FootprintPoint` per offset, in the order given.

    Raises:
        PrahvInputError: no offsets, bad sizes or an unknown method.

    Example:
        >>> pts = solve_footprint(glide_problem(paper_model(), "B(30,10-5,5)"), [0.0, 90.0])  # doctest: +SKIP
    """
    offsets = [float(d) for d in heading_offsets_deg]
    if not offsets:
        raise PrahvInputError("a footprint needs at least one heading offset")
    probs = [glide_3d_problem(problem, heading_offset_deg=d, heading0_deg=heading0_deg, rotating=rotating) for d in offsets]
    guesses = [glide_3d_guess(problem, heading_offset_deg=d, heading0_deg=heading0_deg) for d in offsets]
    sizes = dict(n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval)
    if method == "batch":
        sols = solve_ocp_batch(probs, guesses=guesses, options=options, programs=programs, **sizes)
    elif method == "queue":
        order = sorted(range(len(offsets)), key=lambda i: offsets[i])  # neighbours in the list are close
        # the one cold start: the offset nearest the maximum down-range (the others may have several local optima,
        # e.g. near 85 deg, where a cold start can end on the lesser one; continuation from 0 follows the best)
        first = min(range(len(order)), key=lambda k: abs(offsets[order[k]]))

        def report(info):  # the lanes' problems as heading offsets [deg]
            lanes_info = [None if ln is None else {**ln, "heading_offset_deg": offsets[order[ln["problem"]]]} for ln in info["lanes"]]
            progress({**info, "lanes": lanes_info})

        ordered = solve_ocp_queue([probs[i] for i in order], guesses=[guesses[i] for i in order], options=options,
                                  programs=programs, lanes=lanes, every=every, continuation=True, starts=[first],
                                  sweep_back=sweep_back,
                                  progress=None if progress is None else report, **sizes)
        sols = [None] * len(offsets)
        for i, sol in zip(order, ordered):
            sols[i] = sol
    else:
        raise PrahvInputError(f"method must be 'queue' or 'batch', got {method!r}")
    return [_footprint_point(sol, heading_offset_deg=d, heading0_deg=heading0_deg) for d, sol in zip(offsets, sols)]


def _footprint_point(sol: OCPSolution, *, heading_offset_deg: float, heading0_deg: float) -> FootprintPoint:
    """The `FootprintPoint` of one solved 3-D glide (offset and initial heading [deg])."""
    dr, cr = landing_coordinates(jnp.asarray(sol.final_state), heading0=heading0_deg * units.DEG)
    return FootprintPoint(heading_offset=heading_offset_deg * units.DEG, downrange=float(dr), crossrange=float(cr),
                          final_time=sol.final_time, converged=sol.converged, solution=sol)


def solve_glide_3d(
    problem: GlideProblem,
    *,
    heading_offset_deg: float = 0.0,
    heading0_deg: float = 90.0,
    rotating: bool = False,
    n_segments: int = 10,
    intervals_per_segment: int = 2,
    steps_per_interval: int = 4,
    options: SolverOptions | None = None,
    programs: ProgramCache | None = None,
) -> FootprintPoint:
    """One 3-D glide (maximum down-range for offset 0, maximum cross-range for offset 90 deg).

    Args:
        problem: the glide problem.
        heading_offset_deg: direction of the maximised projection [deg].
        heading0_deg: initial heading [deg].
        rotating: include the Earth's rotation.
        n_segments, intervals_per_segment, steps_per_interval: transcription sizes.
        options: interior-point options.
        programs: a `ProgramCache` (compiled programs reused across calls), or None.

    Returns:
        A `FootprintPoint`.

    Example:
        >>> p = solve_glide_3d(glide_problem(paper_model(), "B(30,10-5,5)"))  # doctest: +SKIP
    """
    ocp = glide_3d_problem(problem, heading_offset_deg=heading_offset_deg, heading0_deg=heading0_deg, rotating=rotating)
    sol = solve_ocp(ocp, n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval,
                    guess=glide_3d_guess(problem, heading_offset_deg=heading_offset_deg, heading0_deg=heading0_deg), options=options,
                    programs=programs)
    return _footprint_point(sol, heading_offset_deg=heading_offset_deg, heading0_deg=heading0_deg)
