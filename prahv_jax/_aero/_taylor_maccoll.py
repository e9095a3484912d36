r"""Exact conical flow (Taylor-Maccoll) and the exact tangent-cone pressure model.

Behind a conical shock of angle beta at Mach M the flow is conical; with velocities scaled by the
limiting speed V_max, V_r' = V_theta and (Anderson, *Modern Compressible Flow*, Eq. 10.15)

    V_theta' = [V_theta^2 V_r - h (1 - V_r^2 - V_theta^2)(2 V_r + V_theta cot theta)]
               / [h (1 - V_r^2 - V_theta^2) - V_theta^2],        h = (g - 1) / 2,

integrated from the shock (oblique-shock values) towards the body until V_theta = 0, which is the
cone surface theta_c. Here V_theta itself is the independent variable (it rises monotonically
from its post-shock value to 0 while theta falls, and dV_theta/dtheta = -2 V_r is finite at the
surface), so a fixed number of classical RK4 steps ends exactly on the surface: no event location,
one compiled program, and derivatives by forward-mode autodiff. The surface pressure follows from
the isentropic compression between the post-shock state and the surface Mach number.

`TaylorMaccollCone` needs Cp at arbitrary cone angles per panel, but the ODE runs from a shock
angle, and solving it per condition (tens of ODE solves and a golden-section search for the
largest cone) costs far more than the panels. So the ODE is solved offline: `cone_fit_rows`
finds, at 97 Mach numbers from 1.15 to 60, the largest attached cone (golden-section search) and
the shock angle of the cone through each `_pressure_fit` node (bisection), and fits
Cp(sin theta_c) there; the rows are stored in `_cone_fit_table` (scripts/gen_cone_fit_table.py).
At run time a condition interpolates the rows (cubic Lagrange in log(M - 1); the fit
coefficients are linear in the node values, so this interpolates the Taylor-Maccoll Cp at fixed
fractions of the largest cone) and a panel evaluates the fit. Beyond the largest attached cone
angle it goes over to the same Newtonian form as `TangentWedge` (continuous, K(M) at 90 deg).
Accuracy against pygasflow's Taylor-Maccoll solutions: tests/test_exact_gas_dynamics.py.
Hand-written, not scipy or pygasflow, because it must be JAX (vectorised, differentiable,
jit-compiled).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .._custom_types import Array, ArrayLike, Float
from ._pressure import AbstractPressureModel, stagnation_pressure_coefficient
from ._pressure_fit import fit_coefficients, fit_evaluate, fit_node_sines, fit_root_argument, interpolate_stored_rows

_RK4_STEPS = 24
_GOLDEN_STEPS = 48
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


def _shock_state(beta, mach, gamma):
    """(p2/p1, M2, deflection) behind an oblique shock of angle beta [rad] at Mach."""
    m2 = mach * mach
    sb, cb = jnp.sin(beta), jnp.cos(beta)
    mn1 = m2 * sb * sb
    defl = jnp.arctan(2.0 * (cb / sb) * (mn1 - 1.0) / (m2 * (gamma + cb * cb - sb * sb) + 2.0))
    h = 0.5 * (gamma - 1.0)
    mn2 = (1.0 + h * mn1) / (gamma * mn1 - h)
    mach2 = jnp.sqrt(mn2) / jnp.sin(beta - defl)
    p21 = 1.0 + 2.0 * gamma / (gamma + 1.0) * (mn1 - 1.0)
    return p21, mach2, defl


def cone_solution(beta: Float[ArrayLike, ""], mach: Float[ArrayLike, ""], *, gamma: float = c.GAMMA_AIR, steps: int = _RK4_STEPS) -> tuple[Float[Array, ""], Float[Array, ""], Float[Array, ""]]:
    """Taylor-Maccoll solution for a conical shock of angle beta [rad] at Mach [-].

    Args:
        beta: shock angle [rad], between the Mach angle (excluded) and 90 deg.
        mach: free-stream Mach number [-].
        gamma: ratio of specific heats [-].

    Returns:
        (cone half-angle theta_c [rad], surface Cp [-], surface Mach number [-]).

    Example:
        >>> th, cp, mc = cone_solution(math.radians(17.71484), 4.0)   # pygasflow's M 4, 10 deg cone
        >>> round(math.degrees(float(th)), 3), round(float(mc), 3)
        (10.0, 3.531)
    """
    beta = jnp.asarray(beta, float)
    mach = jnp.asarray(mach, beta.dtype)
    h = 0.5 * (gamma - 1.0)
    p21, mach2, defl = _shock_state(beta, mach, gamma)
    v2 = jnp.sqrt(h * mach2 * mach2 / (1.0 + h * mach2 * mach2))
    vr0 = v2 * jnp.cos(beta - defl)
    vt0 = -v2 * jnp.sin(beta - defl)

    def rhs(vt, y):
        th, vr = y
        q = h * (1.0 - vr * vr - vt * vt)
        f = (vt * vt * vr - q * (2.0 * vr + vt * jnp.cos(th) / jnp.sin(th))) / (q - vt * vt)  # dVt/dtheta
        return jnp.stack([1.0 / f, vt / f])

    # V_theta = vt0 (1 - xi^2), xi in [0, 1]: small steps at the shock, where the equation is
    # nearly 0/0 for weak shocks (the denominator vanishes on the Mach cone)
    def rhs_xi(xi, y):
        return rhs(vt0 * (1.0 - xi * xi), y) * (-2.0 * vt0 * xi)

    dxi = 1.0 / steps

    def step(y, i):
        xi = i * dxi
        k1 = rhs_xi(xi, y)
        k2 = rhs_xi(xi + 0.5 * dxi, y + 0.5 * dxi * k1)
        k3 = rhs_xi(xi + 0.5 * dxi, y + 0.5 * dxi * k2)
        k4 = rhs_xi(xi + dxi, y + dxi * k3)
        return y + dxi / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), None

    y, _ = jax.lax.scan(step, jnp.stack([beta, vr0]), jnp.arange(steps, dtype=beta.dtype))
    theta_c, vc = y[0], y[1]
    mc2 = vc * vc / ((1.0 - vc * vc) * h)
    pc2 = ((1.0 + h * mach2 * mach2) / (1.0 + h * mc2)) ** (gamma / (gamma - 1.0))
    cp = 2.0 / (gamma * mach * mach) * (p21 * pc2 - 1.0)
    return theta_c, cp, jnp.sqrt(mc2)


def cone_detachment(mach: Float[ArrayLike, ""], *, gamma: float = c.GAMMA_AIR) -> tuple[Float[Array, ""], Float[Array, ""]]:
    """Largest cone half-angle with an attached shock and its shock angle (golden-section search).

    Args:
        mach: free-stream Mach number [-] (> 1).
        gamma: ratio of specific heats [-].

    Returns:
        (theta_c,max [rad], beta [rad]); 40.69 deg at Mach 2 (gamma 1.4). Values only (the
        search is wrapped in stop_gradient).

    Example:
        >>> round(math.degrees(float(cone_detachment(2.0)[0])), 2)
        40.69
    """
    mach = jax.lax.stop_gradient(jnp.asarray(mach, float))
    mu = jnp.arcsin(1.0 / mach)
    theta = lambda b: cone_solution(b, mach, gamma=gamma)[0]  # noqa: E731
    lo, hi = mu + 1e-4, jnp.asarray(0.5 * math.pi - 1e-4, mach.dtype)

    def body(carry, _):
        lo, hi = carry
        x1 = hi - _INV_PHI * (hi - lo)
        x2 = lo + _INV_PHI * (hi - lo)
        left = theta(x1) > theta(x2)
        return (jnp.where(left, lo, x1), jnp.where(left, x2, hi)), None

    (lo, hi), _ = jax.lax.scan(body, (lo, hi), None, length=_GOLDEN_STEPS)
    beta = 0.5 * (lo + hi)
    return theta(beta), beta


CONE_FIT_START_DEG: float = 0.5
"""Smallest cone angle of the stored fit [deg]: below it the ODE started next to the Mach cone is
unreliable, and the model uses the slender-cone form s^2 (a + b s) matched in value and slope."""
_S_START = math.sin(math.radians(CONE_FIT_START_DEG))


class TaylorMaccollCone(AbstractPressureModel):
    """Exact tangent-cone: Cp of the Taylor-Maccoll cone of half-angle delta at each panel; final.

    The Taylor-Maccoll Cp(sin theta_c) of each Mach number is the `_pressure_fit` polynomial,
    whose coefficients (with s_max and Cp at the largest attached cone) are stored at 97 Mach
    numbers from 1.15 to 60 (`_cone_fit_table`, generated by `cone_fit_rows`) and interpolated per
    condition by a cubic Lagrange polynomial in log(M - 1); outside that range the end rows are
    used. Per panel the fit is evaluated (one square root and one Horner sum); beyond the largest
    attached cone a Newtonian form continuous there and K(M) at 90 deg; leeward panels 0. Checked
    against pygasflow's Taylor-Maccoll solutions at Mach 2-20 (tests/test_exact_gas_dynamics.py);
    no ODE runs at run time.

    The per-condition term is (s_max, 1 / (s_max - s_start), fit coefficients, s_max^2, Cp_max,
    detached slope, a, b of the slender-cone form below `CONE_FIT_START_DEG`) [-].

    Example:
        >>> round(float(TaylorMaccollCone()(math.sin(math.radians(10.0)), 10.0)), 4)  # REFERENCES.md 0.06670
        0.0667
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """(s_max, 1 / (s_max - s_start), fit coefficients, s_max^2, Cp_max, (K - Cp_max) / (1 - s_max^2),
        a, b) [-] per condition."""
        if gamma != c.GAMMA_AIR:
            raise ValueError("the stored Taylor-Maccoll fit is for gamma = 1.4 (regenerate it for another gamma)")
        from ._cone_fit_table import LOG_MACH_MINUS_ONE, ROWS  # lazy: generated by scripts/gen_cone_fit_table.py, which imports this module

        m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0 + 1e-3)
        row = interpolate_stored_rows(ROWS, LOG_MACH_MINUS_ONE, m, n_coef=len(ROWS[0]) - 2)
        coef, s_max, cp_max = row[..., :-2], row[..., -2], row[..., -1]
        k = stagnation_pressure_coefficient(m, gamma=gamma)
        s_lo = _S_START
        inv_span = 1.0 / (s_max - s_lo)
        # slender-cone form below s_lo: s^2 (a + b s), value and slope of the fit at s_lo
        cp_lo, dcp_lo = jax.jvp(lambda x: fit_evaluate(x, s_max, inv_span, coef), (jnp.full_like(s_max, s_lo),),
                                (jnp.ones_like(s_max),))
        b = (dcp_lo - 2.0 * cp_lo / s_lo) / (s_lo * s_lo)
        a = cp_lo / (s_lo * s_lo) - b * s_lo
        return (s_max, inv_span, coef, s_max * s_max, cp_max, (k - cp_max) / (1.0 - s_max * s_max), a, b)

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] and the per-condition term."""
        return self.cp_from_root(sin_delta, term, None)

    def root_argument(self, sin_delta, term):
        """The fit's w^2 [-] (`fit_root_argument`)."""
        s_max, inv_span = term[0], term[1]
        return fit_root_argument(jnp.minimum(jnp.clip(jnp.asarray(sin_delta), 0.0, 1.0), s_max), s_max, inv_span)

    def cp_from_root(self, sin_delta, term, root):
        """Cp [-] given root = sqrt(`root_argument`) [-], or None to take it here."""
        s_max, inv_span, coef, s2_max, cp_max, slope, a, b = term
        s = jnp.clip(jnp.asarray(sin_delta), 0.0, 1.0)
        s2 = s * s
        cp_fit = fit_evaluate(jnp.minimum(s, s_max), s_max, inv_span, coef, w=root)
        cp = jnp.where(s < _S_START, s2 * (a + b * s), cp_fit)
        return jnp.where(s2 < s2_max, cp, cp_max + slope * (s2 - s2_max))


CONE_FIT_LOG_MACH_MINUS_ONE: tuple[float, float, int] = (math.log(0.15), math.log(59.0), 97)
"""Grid of the stored cone fit: (first, last, count) of log(M - 1), uniform (Mach 1.15 to 60)."""
_BISECTION_STEPS = 60
_OFFLINE_RK4_STEPS = 800  # the ODE is stiff next to the Mach cone (weak shocks): many steps offline


def cone_fit_rows(machs, *, gamma: float = c.GAMMA_AIR):
    """Rows of the stored cone fit at Mach numbers `machs`: (fit coefficients, s_max, Cp_max) [-].

    For each Mach number: the largest attached cone (`cone_detachment`), the shock angle of the
    cone through each `_pressure_fit` node sine (bisection on beta, 60 steps, theta_c(beta)
    increases monotonically up to detachment), its Taylor-Maccoll Cp, and the fit coefficients.
    This is the generator of `_cone_fit_table` (scripts/gen_cone_fit_table.py); the model reads the
    stored rows and never runs the ODE at run time.

    Args:
        machs: Mach numbers [-] (> 1), shape (n,).
        gamma: ratio of specific heats [-].

    Returns:
        Array (n, FIT_DEGREE + 3) [-]: coefficients, s_max = sin(theta_c,max), Cp at theta_c,max.
    """
    machs = jnp.asarray(machs, float)

    def row(mach):
        theta_max, beta_d = cone_detachment(mach, gamma=gamma)
        s_max = jnp.sin(theta_max)
        s_lo = _S_START
        targets = jnp.arcsin(fit_node_sines(s_max, s_lo))
        mu = jnp.arcsin(1.0 / mach)

        def solve(target):
            def body(_, lohi):
                lo, hi = lohi
                mid = 0.5 * (lo + hi)
                below = cone_solution(mid, mach, gamma=gamma, steps=_OFFLINE_RK4_STEPS)[0] < target
                return jnp.where(below, mid, lo), jnp.where(below, hi, mid)

            lo, hi = jax.lax.fori_loop(0, _BISECTION_STEPS, body, (mu + 1e-12, beta_d))
            return cone_solution(0.5 * (lo + hi), mach, gamma=gamma, steps=_OFFLINE_RK4_STEPS)[1]

        cp_nodes = jax.vmap(solve)(targets)
        cp_max = cone_solution(beta_d, mach, gamma=gamma, steps=_OFFLINE_RK4_STEPS)[1]
        return jnp.concatenate([fit_coefficients(cp_nodes, fit_node_sines(s_max, s_lo)), jnp.stack([s_max, cp_max])])

    return jax.jit(jax.vmap(row))(machs)


def cone_fit_machs() -> np.ndarray:
    """The Mach numbers of the stored cone-fit rows [-] (`CONE_FIT_LOG_MACH_MINUS_ONE`)."""
    a, b, n = CONE_FIT_LOG_MACH_MINUS_ONE
    return 1.0 + np.exp(np.linspace(a, b, n))
