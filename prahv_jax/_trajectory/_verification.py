"""Re-simulation check of an optimised glide (the paper's PCHIP + ode45 check), as one compiled program.

The optimal control, sampled on the dense grid, is interpolated by a piecewise-cubic Hermite
interpolant (PCHIP: Fritsch-Carlson monotone slopes with the weighted harmonic mean of Fritsch and
Butland and the shape-preserving three-point end slopes of Moler's ``pchiptx`` -- the algorithm of
`scipy.interpolate.PchipInterpolator`) and the Eq. 13 dynamics are integrated from the optimised
initial state with an adaptive 8th-order Dormand-Prince solver (`diffrax.Dopri8`, PID step control
at rtol = atol = 1e-10 on scaled states, the control breakpoints as jump times). The end state is
compared with the boundary values; the largest continuity defect between shooting segments is read
from the solution's nodes.

Why PCHIP is written here rather than taken from scipy: scipy's interpolant is built on the host,
so the check was a scipy call, then a separately traced diffrax program, then another traced
program for the defects. Computing the PCHIP slopes in JAX makes the whole check -- interpolant,
adaptive integration, errors -- one pure function of the transcription's arrays and the dense
trajectory (`resimulation_outputs`), which `resimulate` compiles once per structure and, given a
`ProgramCache` with a folder, keeps serialised on disk (`jax.export`) like the solver, so a warm
``prahv glide`` re-simulates without tracing or compiling. The slopes are tested equal to scipy's
(tests/test_trajectory_verification.py). The integration runs in normalised time s = t / t_f in
[0, 1]: with fixed t0, t1 and dt0 diffrax needs no run-time argument check, which would be a host
callback (a program with host callbacks can be neither serialised nor persistently cached).

The same program re-simulates the optimal control on another aero model: pass a transcription
whose vehicle carries that model (``prahv glide --model panel`` flies the surrogate's optimal
alpha(t) on the panel engine this way); its path and range integrals are states of the
re-simulation, so the re-simulated path and range are reported too.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, Float

_STATE_SCALE = (1e4, 1e3, 1.0, 1e6, 1e6)
"""Scales of [h [m], v [m/s], gamma [rad], path [m], range [m]] in the step-size control (rtol, atol act on y / scale)."""
_TRAJECTORY_KEYS = ("time", "altitude", "speed", "flight_path_angle", "alpha", "node_altitude", "node_speed",
                    "node_flight_path_angle", "final_time")
"""The entries of a dense trajectory (`Transcription.trajectory`) the re-simulation reads."""


class Resimulation(NamedTuple):
    """Outcome of `resimulate` (SI, host values).

    Attributes:
        time: output times [s]. altitude [m], speed [m/s], flight_path_angle [rad], alpha [rad]:
            re-simulated trajectory at `time`.
        final_altitude: h(t_f) [m]. final_speed: v(t_f) [m/s]. final_mach: local Mach at t_f [-].
        altitude_error: |h(t_f) - h_f| / h_f [-]. speed_error: |v(t_f) - v_f| / v_f [-].
        max_state_deviation: largest |x_resim - x_shooting| on the dense grid, per state
            (h [m], v [m/s], gamma [rad]).
        max_continuity_defect: largest |x_{k+1} - Phi_k(x_k)| between segments (h [m], v [m/s],
            gamma [rad]).
        path_length: re-simulated integral v dt to t_f [m]. range: re-simulated integral
            v cos(gamma) dt to t_f [m] (flat-Earth down-range of Eq. 13).
        steps: accepted adaptive steps [-].
    """

    time: np.ndarray
    altitude: np.ndarray
    speed: np.ndarray
    flight_path_angle: np.ndarray
    alpha: np.ndarray
    final_altitude: float
    final_speed: float
    final_mach: float
    altitude_error: float
    speed_error: float
    max_state_deviation: tuple[float, float, float]
    max_continuity_defect: tuple[float, float, float]
    path_length: float
    range: float
    steps: int


def pchip_slopes(x: Float[Array, " m"], y: Float[Array, " m"]) -> Float[Array, " m"]:
    """PCHIP node slopes dy/dx (the algorithm of `scipy.interpolate.PchipInterpolator`), traceable.

    Interior nodes: 0 where the neighbouring secant slopes differ in sign or one is 0, else their
    weighted harmonic mean (Fritsch and Butland); end nodes: the one-sided three-point estimate,
    set to 0 when its sign differs from the end secant and clipped to 3x that secant when the first
    two secants differ in sign (Moler, Numerical Computing with MATLAB, 3.6). Two nodes: the secant.

    Args:
        x: strictly increasing abscissae (m >= 2) [any unit, e.g. s].
        y: ordinates [any unit, e.g. rad].

    Returns:
        Slopes at the nodes [unit of y / unit of x].

    Example:
        >>> import numpy as np
        >>> [round(float(d), 6) for d in pchip_slopes(np.arange(4.0), np.array([0.0, 1.0, 1.0, 3.0]))]
        [1.5, 0.0, 0.0, 3.0]
    """
    x, y = jnp.asarray(x), jnp.asarray(y)
    h = jnp.diff(x)
    m = jnp.diff(y) / h
    if x.shape[0] == 2:
        return jnp.stack([m[0], m[0]])
    w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
    flat = (jnp.sign(m[1:]) != jnp.sign(m[:-1])) | (m[1:] == 0.0) | (m[:-1] == 0.0)
    m0 = jnp.where(flat, 1.0, m[:-1])  # double where: no division by a zero secant, in values or gradients
    m1 = jnp.where(flat, 1.0, m[1:])
    interior = jnp.where(flat, 0.0, (w1 + w2) / (w1 / m0 + w2 / m1))

    def edge(h0, h1, s0, s1):
        d = ((2.0 * h0 + h1) * s0 - h0 * s1) / (h0 + h1)
        clip = (jnp.sign(s0) != jnp.sign(s1)) & (jnp.abs(d) > 3.0 * jnp.abs(s0))
        return jnp.where(jnp.sign(d) != jnp.sign(s0), 0.0, jnp.where(clip, 3.0 * s0, d))

    return jnp.concatenate([edge(h[0], h[1], m[0], m[1])[None], interior, edge(h[-1], h[-2], m[-1], m[-2])[None]])


def pchip_coefficients(x: Float[Array, " m"], y: Float[Array, " m"]) -> Float[Array, "4 m-1"]:
    """Per-interval cubic coefficients of the PCHIP interpolant, highest power first (scipy's ``PPoly.c`` layout).

    Args:
        x: strictly increasing abscissae [any unit]. y: ordinates [any unit].

    Returns:
        ``(4, m - 1)`` coefficients of ``(x - x_i)^3 .. (x - x_i)^0`` on interval i.
    """
    x, y = jnp.asarray(x), jnp.asarray(y)
    d = pchip_slopes(x, y)
    h = jnp.diff(x)
    s = jnp.diff(y) / h
    t = (d[:-1] + d[1:] - 2.0 * s) / h
    return jnp.stack([t / h, (s - d[:-1]) / h - t, d[:-1], y[:-1]])


def pchip_control(t: Float[Array, " m"], alpha: Float[Array, " m"]):
    """JAX-evaluable PCHIP interpolant of alpha(t) [rad] from samples (t [s] strictly increasing).

    Returns:
        ``(breaks, coefficients, evaluate)`` where ``evaluate(t)`` is traceable.

    Example:
        >>> import numpy as np
        >>> b, c, ev = pchip_control(np.linspace(0, 1, 5), np.linspace(0, 1, 5) ** 2)
        >>> round(float(ev(0.5)), 6)
        0.25
    """
    breaks = jnp.asarray(t, float)
    coef = pchip_coefficients(breaks, jnp.asarray(alpha, float))

    def evaluate(tt):
        return _pchip_at(breaks, coef, tt)

    return breaks, coef, evaluate


def _pchip_at(breaks, coef, tt):
    """Piecewise cubic with highest-power-first coefficients (4, m-1) on breaks (m,) at tt."""
    i = jnp.clip(jnp.searchsorted(breaks, tt, side="right") - 1, 0, breaks.shape[0] - 2)
    d = tt - breaks[i]
    c3, c2, c1, c0 = coef[0, i], coef[1, i], coef[2, i], coef[3, i]
    return ((c3 * d + c2) * d + c1) * d + c0


def segment_knots(x: Float[Array, "N S1"]) -> Float[Array, " m"]:
    """Dense-grid values (N, S + 1) without the repeated point at each segment join: (N S + 1,) [unit of x]."""
    return jnp.concatenate([x[0, :1], jnp.ravel(x[:, 1:])])


def resimulation_outputs(tr, traj: dict, *, rtol: float = 1e-10, atol: float = 1e-10, n_out: int = 401) -> dict:
    """The re-simulation check as a pure, traceable function (`resimulate` compiles it).

    Args:
        tr: the `Transcription` whose dynamics (``tr.rates``) are integrated -- the one the
            solution belongs to, or one with another aero model.
        traj: the solution's dense trajectory (the `_TRAJECTORY_KEYS` entries of
            `Transcription.trajectory`; time (N, S + 1) [s], states SI, alpha [rad]).
        rtol, atol: step-control tolerances on the scaled states [-].
        n_out: output points, evenly spaced in time [-].

    Returns:
        dict of arrays: ``time`` (n_out,) [s], ``states`` (n_out, 5) [h, v, gamma, path, range]
        (SI), ``alpha`` (n_out,) [rad], ``final`` (5,) the end state at t_f, ``final_sound_speed``
        [m/s], ``max_state_deviation`` (3,) and ``max_continuity_defect`` (3,) (h [m], v [m/s],
        gamma [rad]), ``steps`` accepted steps.
    """
    import diffrax  # lazy: only where the check is traced (a cached program needs no diffrax)

    scale = jnp.asarray(_STATE_SCALE)
    t_u = segment_knots(traj["time"])
    tf = jnp.asarray(traj["final_time"])
    breaks, coef, evaluate = pchip_control(t_u, segment_knots(traj["alpha"]))

    def field(s, y, args):  # normalised time s = t / t_f (fixed limits: no run-time argument check)
        return tf * tr.rates(y * scale, evaluate(tf * s)) / scale

    y0 = jnp.stack([traj["altitude"][0, 0], traj["speed"][0, 0], traj["flight_path_angle"][0, 0], 0.0, 0.0])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        diffrax.Dopri8(),
        t0=0.0,
        t1=1.0,
        dt0=1e-3,
        y0=y0 / scale,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, jump_ts=t_u / tf),
        saveat=diffrax.SaveAt(t1=True, dense=True),
        max_steps=100_000,
        throw=False,
    )
    s_out = jnp.linspace(0.0, 1.0, n_out)
    final = sol.ys[-1] * scale
    out = (jax.vmap(sol.evaluate)(s_out) * scale).at[-1].set(final)
    dense = jax.vmap(sol.evaluate)(jnp.clip(t_u / tf, 0.0, 1.0)) * scale
    solution = jnp.stack([segment_knots(traj[k]) for k in ("altitude", "speed", "flight_path_angle")], -1)
    nodes = jnp.stack([traj[k][1:] for k in ("node_altitude", "node_speed", "node_flight_path_angle")], -1)
    ends = jnp.stack([traj[k][:, -1] for k in ("altitude", "speed", "flight_path_angle")], -1)
    return {
        "time": tf * s_out,
        "states": out,
        "alpha": jax.vmap(evaluate)(tf * s_out),
        "final": final,
        "final_sound_speed": tr.problem.vehicle.atmosphere(final[0]).speed_of_sound,
        "max_state_deviation": jnp.max(jnp.abs(dense[:, :3] - solution), axis=0),
        "max_continuity_defect": jnp.max(jnp.abs(nodes - ends), axis=0),  # x_{k+1} - Phi_k(x_k)
        "steps": sol.stats["num_accepted_steps"],
    }


@eqx.filter_jit
def _resimulation_jit(tr, traj, *, rtol: float, atol: float, n_out: int):
    """`resimulation_outputs` under JAX's own jit cache (calls without a `ProgramCache`)."""
    return resimulation_outputs(tr, traj, rtol=rtol, atol=atol, n_out=n_out)


def trajectory_of(transcription, z):
    """`Transcription.trajectory` compiled once per transcription structure (sizes, constraints; any case)."""
    return _trajectory(transcription.with_array_boundary(), z)


def evaluate_of(transcription, z):
    """`Transcription.evaluate` compiled once per transcription structure (any case)."""
    return _evaluate(transcription.with_array_boundary(), z)


@eqx.filter_jit
def _trajectory(tr, z):
    return tr.trajectory(z)


@eqx.filter_jit
def _evaluate(tr, z):
    return tr.evaluate(z)


def resimulate(transcription, z: Float[Array, " n"] | None = None, *, rtol: float = 1e-10, atol: float = 1e-10,
               n_out: int = 401, trajectory: dict | None = None, programs=None) -> Resimulation:
    """Re-simulate the PCHIP-interpolated optimal control with adaptive Dopri8 (one compiled program).

    Args:
        transcription: the `Transcription` whose dynamics are integrated: the one the solution
            belongs to, or the same sizes with another aero model (a surrogate's optimum flown on
            the model it was fitted to).
        z: solution vector (used only when ``trajectory`` is None).
        rtol, atol: step-control tolerances (scaled states) [-].
        n_out: output points [-].
        trajectory: the solution's dense trajectory (`Transcription.trajectory`) if already at
            hand, else computed here from z.
        programs: a `ProgramCache` to compile into (serialised on disk when it has a folder), or
            None for JAX's in-memory jit cache.

    Returns:
        A `Resimulation`.

    Example:
        >>> # r = resimulate(tr, solution.z); r.altitude_error < 1e-3
    """
    tr = transcription
    if trajectory is None:
        if z is None:
            raise ValueError("resimulate needs z or trajectory")
        trajectory = trajectory_of(tr, z)
    traj = {k: jax.device_put(trajectory[k]) for k in _TRAJECTORY_KEYS}  # not jnp.asarray: no eager program per array
    tra = tr.with_array_boundary()
    opts = dict(rtol=float(rtol), atol=float(atol), n_out=int(n_out))
    if programs is None:
        out = _resimulation_jit(tra, traj, **opts)
    else:
        dyn, static = eqx.partition(tra, eqx.is_array)

        def run(d, tj):
            return resimulation_outputs(eqx.combine(d, static), tj, **opts)

        out = programs.compiled(run, ("resimulation", static), tuple(sorted(opts.items())), (dyn, traj))(dyn, traj)
    out = {k: np.asarray(v) for k, v in out.items()}
    b = tr.problem.boundary
    states, final = out["states"], out["final"]
    hf, vf = float(final[0]), float(final[1])
    return Resimulation(
        time=out["time"],
        altitude=states[:, 0],
        speed=states[:, 1],
        flight_path_angle=states[:, 2],
        alpha=out["alpha"],
        final_altitude=hf,
        final_speed=vf,
        final_mach=float(vf / out["final_sound_speed"]),
        altitude_error=float(abs(hf - b.hf) / b.hf),
        speed_error=float(abs(vf - b.vf) / b.vf),
        max_state_deviation=tuple(float(x) for x in out["max_state_deviation"]),
        max_continuity_defect=tuple(float(x) for x in out["max_continuity_defect"]),
        path_length=float(final[3]),
        range=float(final[4]),
        steps=int(out["steps"]),
    )
