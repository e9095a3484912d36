"""Re-simulation check of an optimised glide (the paper's PCHIP + ode45 check).

The optimal control, sampled on the dense grid, is interpolated by a piecewise-cubic Hermite
interpolant (PCHIP, `scipy.interpolate.PchipInterpolator`) and the Eq. 13 dynamics are integrated
from the optimised initial state with an adaptive 8th-order Dormand-Prince solver (`diffrax.Dopri8`,
PID step control at rtol = atol = 1e-10, control breakpoints as jump times). The end state is
compared with the boundary values; the largest continuity defect between shooting segments is read
from the solution.
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.interpolate import PchipInterpolator

from .._custom_types import Array, Float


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
    p = PchipInterpolator(np.asarray(t, float), np.asarray(alpha, float))
    breaks = jnp.asarray(p.x)
    coef = jnp.asarray(p.c)  # (4, m-1), highest power first

    def evaluate(tt):
        return _pchip_at(breaks, coef, tt)

    return breaks, coef, evaluate


def _pchip_at(breaks, coef, tt):
    """Piecewise cubic with highest-power-first coefficients (4, m-1) on breaks (m,) at tt."""
    i = jnp.clip(jnp.searchsorted(breaks, tt, side="right") - 1, 0, breaks.shape[0] - 2)
    d = tt - breaks[i]
    c3, c2, c1, c0 = coef[0, i], coef[1, i], coef[2, i], coef[3, i]
    return ((c3 * d + c2) * d + c1) * d + c0


@eqx.filter_jit
def _integrate(tr, breaks, coef, tf, y0, ts_out, t_dense, *, rtol: float, atol: float):
    """Adaptive Dopri8 run of the dynamics under the PCHIP control (compiled once per structure:
    pass the transcription `with_array_boundary`)."""
    scale = jnp.array([1e4, 1e3, 1.0, 1e6, 1e6])

    def field(tt, y, args):
        return tr.rates(y * scale, _pchip_at(breaks, coef, tt)) / scale

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        diffrax.Dopri8(),
        t0=0.0,
        t1=tf,
        dt0=tf / 1000.0,
        y0=y0 / scale,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, jump_ts=breaks),
        saveat=diffrax.SaveAt(t1=True, dense=True),
        max_steps=100_000,
        throw=False,
    )
    out = jax.vmap(sol.evaluate)(ts_out) * scale
    out = out.at[-1].set(sol.ys[-1] * scale)
    dense = jax.vmap(sol.evaluate)(jnp.clip(t_dense, 0.0, tf)) * scale
    return out, dense, jax.vmap(lambda tt: _pchip_at(breaks, coef, tt))(ts_out)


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


def resimulate(transcription, z: Float[Array, " n"], *, rtol: float = 1e-10, atol: float = 1e-10, n_out: int = 401,
               trajectory: dict | None = None) -> Resimulation:
    """Re-simulate the PCHIP-interpolated optimal control with adaptive Dopri8.

    Args:
        transcription: the `Transcription` the solution belongs to.
        z: solution vector.
        rtol, atol: step-control tolerances (scaled states).
        n_out: output points.
        trajectory: the solution's dense trajectory (`Transcription.trajectory`) if already at
            hand, else computed here.

    Returns:
        A `Resimulation`.

    Example:
        >>> # r = resimulate(tr, solution.z); r.altitude_error < 1e-3
    """
    tr = transcription
    traj = trajectory if trajectory is not None else trajectory_of(tr, z)
    t = np.asarray(traj["time"]).ravel()
    a = np.asarray(traj["alpha"]).ravel()
    keep = np.concatenate([[True], np.diff(t) > 1e-12 * max(1.0, t[-1])])
    t_u, a_u = t[keep], a[keep]
    breaks, coef, _ = pchip_control(t_u, a_u)
    tf = float(traj["final_time"])
    y0 = jnp.array([traj["altitude"][0, 0], traj["speed"][0, 0], traj["flight_path_angle"][0, 0], 0.0, 0.0])
    ts_out = jnp.linspace(0.0, tf, n_out)
    out, dense, alpha_out = (
        np.asarray(x)
        for x in _integrate(tr.with_array_boundary(), breaks, coef, jnp.asarray(tf), y0, ts_out, jnp.asarray(t_u), rtol=rtol, atol=atol)
    )
    b = tr.problem.boundary
    hf, vf = out[-1, 0], out[-1, 1]
    a_f = float(tr.problem.vehicle.atmosphere(hf).speed_of_sound)
    dev = np.abs(dense[:, :3] - np.stack([np.asarray(traj[k]).ravel()[keep] for k in ("altitude", "speed", "flight_path_angle")], -1)).max(0)
    _, c, _ = evaluate_of(tr, z)
    cont = np.abs(np.asarray(c)[: 3 * tr.n_segments].reshape(-1, 3)).max(0) * np.array([1e4, 1e3, 1.0])
    return Resimulation(
        time=np.asarray(ts_out),
        altitude=out[:, 0],
        speed=out[:, 1],
        flight_path_angle=out[:, 2],
        alpha=alpha_out,
        final_altitude=float(hf),
        final_speed=float(vf),
        final_mach=float(vf / a_f),
        altitude_error=float(abs(hf - b.hf) / b.hf),
        speed_error=float(abs(vf - b.vf) / b.vf),
        max_state_deviation=tuple(float(x) for x in dev),
        max_continuity_defect=tuple(float(x) for x in cont),
    )
