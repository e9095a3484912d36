r"""Prandtl-Meyer expansion of a calorically perfect gas, and the leeward (expansion) pressure model.

nu(M) = sqrt((g+1)/(g-1)) arctan(sqrt((g-1)/(g+1) (M^2 - 1))) - arctan(sqrt(M^2 - 1)), which tends
to nu_max = pi/2 (sqrt((g+1)/(g-1)) - 1) (130.45 deg for g = 1.4) as M -> infinity. A leeward panel
turned away from the free stream by -delta expands the flow isentropically from M to M2 with
nu(M2) = nu(M) - delta (delta < 0), and Cp = 2/(g M^2) [((1 + (g-1)/2 M^2) / (1 + (g-1)/2 M2^2))^(g/(g-1)) - 1].
When nu(M) - delta reaches nu_max the flow expands to vacuum: Cp = -2/(g M^2), the lowest possible.

The inverse M2(nu) has no closed form: it starts from Hall's rational approximation (I. M. Hall,
"Inversion of the Prandtl-Meyer relation", Aeronautical J. 79, 1975, 0.05% in M for g = 1.4) and
takes Halley steps on nu in the variable z = 1/M (nu is nearly linear in z near the vacuum limit,
so it converges there too): one step leaves 3e-12 in nu, two reach machine precision. Hand-written rather than
taken from pygasflow (the test oracle) because it must be pure JAX, vectorised and differentiable;
the derivative flows through the unrolled Halley steps, which at convergence equals the implicit
derivative dM2/dnu = 1 / nu'(M2).

`PrandtlMeyer` never runs the inverse at run time. The expansion is a function of one variable,
nu2 = nu(M) + delta, through the sound-speed ratio g = a2/a1 = sqrt((1 + (g-1)/2 M^2) / (1 + (g-1)/2 M2^2)):
p2/p1 = g^(2g/(g-1)) (g^7 for gamma = 1.4). Unlike Cp, g is analytic through the vacuum point: near
nu_max, a/a0 is an odd analytic function of nu_max - nu (nu_max - nu = k arctan(k y) - arctan(y),
y ~ a/a0), so its continuation beyond nu_max is the mirror image a/a0(nu_max + x) = -a/a0(nu_max - x),
and g clamped at 0 gives the vacuum exactly. Per condition g(delta) is then one smooth function
over the whole lee, sin(delta) in [0, 1], with no per-condition interval (the vacuum needs no
switch); it is fitted as g = 1 + s F(2 w - 1), w = sqrt(1 - s), s = sin(delta) (the square root
carries the arcsin branch point at delta = 90 deg), F of degree 8. Because the interval is fixed, the
coefficients are smooth in the Mach number: they are stored at 97 Mach numbers
(`_prandtl_meyer_fit_table`, generated offline by `prandtl_meyer_fit_rows` with the exact inverse
above) and interpolated per condition like the cone fit (`_pressure_fit.interpolate_stored_rows`).
Per panel the expansion then costs one square root (shared with the windward model), a Horner sum
of degree 8, a clamp and four products (g^7): within 6e-6 of the exact expansion at Mach 2-30
(tests/test_exact_gas_dynamics.py; 1.1e-4 at Mach 1.5, where the sonic point on the compression
side, delta = -nu(M), comes close).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .._custom_types import Array, ArrayLike, Float
from ._pressure import AbstractPressureModel
from ._pressure_fit import (
    fit_coefficients,
    fit_evaluate_root,
    fit_node_sines,
    fit_root_argument,
    interpolate_stored_rows,
    root_monomials,
)

_HALL = (1.3604, 0.0962, -0.5127, -0.6722, -0.3278)  # A, B, C, D, E of Hall (1975), g = 1.4
_NU_MARGIN = 1e-9  # [rad] the inverse is evaluated below nu_max - _NU_MARGIN
_FIT_DEGREE, _FIT_NODES = 8, 24  # fit of g over the whole lee (stored rows; least squares on 24 nodes)
PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE: tuple[float, float, int] = (math.log(0.15), math.log(59.0), 97)
"""Grid of the stored expansion fit: (first, last, count) of log(M - 1), uniform (Mach 1.15 to 60)."""
_PRESSURE_EXPONENT = round(2.0 * c.GAMMA_AIR / (c.GAMMA_AIR - 1.0))  # p2/p1 = (a2/a1)^7 for the stored gamma = 1.4


def _power(x, e: float):
    """x^e [-] for x > 0; a half-integer e (3.5 for gamma = 1.4) by products and one square root."""
    if abs(2.0 * e - round(2.0 * e)) < 1e-12 and 0 < e <= 8:  # 1.4 / 0.4 is 3.4999999999999996
        e = round(2.0 * e) / 2.0
        whole = int(e)
        if e == whole:
            return x**whole
        return jnp.sqrt(x) * x**whole if whole else jnp.sqrt(x)
    return x**e


def prandtl_meyer_max(*, gamma: float = c.GAMMA_AIR) -> float:
    """nu_max = pi/2 (sqrt((g+1)/(g-1)) - 1) [rad], the turning angle to vacuum from Mach 1.

    Example:
        >>> round(math.degrees(prandtl_meyer_max()), 2)
        130.45
    """
    return 0.5 * math.pi * (math.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0)


def prandtl_meyer_angle(mach: Float[ArrayLike, "*batch"], *, gamma: float = c.GAMMA_AIR) -> Float[Array, "*batch"]:
    """Prandtl-Meyer function nu(M) [rad] (0 at Mach 1; M below 1 is taken as 1).

    Example:
        >>> round(math.degrees(float(prandtl_meyer_angle(2.0))), 4)
        26.3798
    """
    m2 = jnp.maximum(jnp.asarray(mach) ** 2, 1.0)
    k = math.sqrt((gamma + 1.0) / (gamma - 1.0))
    ok = m2 > 1.0
    u = jnp.sqrt(jnp.where(ok, m2 - 1.0, 1.0))
    return jnp.where(ok, k * jnp.arctan(u / k) - jnp.arctan(u), 0.0)


def _inverse_z(nu, k, hm, numax, steps=2):
    """z = 1/M [-] from nu [rad] (inside (0, nu_max)); k = sqrt((g+1)/(g-1)), hm = (g-1)/2 (arrays allowed).

    Hall's start (0.05% in M) and `steps` Halley steps on nu(z) (cubic convergence: one step leaves
    ~3e-12 in nu, two reach machine precision); the derivatives are algebraic, so a step costs the
    two arctangents of nu(z), one square root and three divisions:
    nu'(z) = -r / (z^2 + hm) and nu''(z) = z (2 + hm - z^2) / (r (z^2 + hm)^2), r = sqrt(1 - z^2).
    """
    y = jnp.exp((2.0 / 3.0) * jnp.log(nu / numax))  # (nu / nu_max)^(2/3); nu > 0
    a, b, cc, d, e = _HALL
    m = (1.0 + a * y + b * y * y + cc * y**3) / (1.0 + d * y + e * y * y)
    z = jnp.clip(1.0 / jnp.maximum(m, 1.0 + 1e-9), 1e-12, 1.0 - 1e-12)  # z = 1/M
    for _ in range(steps):
        r = jnp.sqrt(1.0 - z * z)
        u = r * (1.0 / z)  # sqrt(M^2 - 1)
        f = k * jnp.arctan(u * (1.0 / k)) - jnp.arctan(u) - nu
        inv_r = 1.0 / r
        newton = -f * (z * z + hm) * inv_r  # f / nu'(z)
        # Halley: z - newton / (1 - newton nu'' / (2 nu')), newton nu'' / nu' = f z (2 + hm - z^2) / r^3
        z = jnp.clip(z - newton / (1.0 - 0.5 * f * z * (2.0 + hm - z * z) * inv_r * inv_r * inv_r), 1e-12, 1.0 - 1e-12)
    return z


def _mach_from_nu(nu, k, hm, numax, steps=2):
    """M [-] from nu [rad] (`_inverse_z`)."""
    return 1.0 / _inverse_z(nu, k, hm, numax, steps)


def mach_from_prandtl_meyer(nu: Float[ArrayLike, "*batch"], *, gamma: float = c.GAMMA_AIR) -> Float[Array, "*batch"]:
    """Inverse Prandtl-Meyer function: M [-] with nu(M) = nu, for 0 < nu < nu_max [rad].

    Args:
        nu: Prandtl-Meyer angle [rad]; clipped to [1e-12, nu_max - 1e-9].
        gamma: ratio of specific heats [-].

    Returns:
        Mach number [-].

    Example:
        >>> round(float(mach_from_prandtl_meyer(math.radians(26.3798))), 4)
        2.0
    """
    numax = prandtl_meyer_max(gamma=gamma)
    k = math.sqrt((gamma + 1.0) / (gamma - 1.0))
    nu = jnp.clip(jnp.asarray(nu), 1e-12, numax - _NU_MARGIN)
    return _mach_from_nu(nu, k, 0.5 * (gamma - 1.0), numax, steps=2)


def expansion_sound_speed_ratio(mach, turn, *, gamma: float = c.GAMMA_AIR):
    """g = a2/a1 [-] after an isentropic expansion of the free stream at `mach` through `turn` [rad],
    continued analytically beyond the vacuum (negative there: the mirror image of a/a0 about nu_max,
    see the module docstring), so p2/p1 = max(g, 0)^(2 gamma/(gamma-1)). Exact inverse (two Halley steps).

    Args:
        mach: free-stream Mach number [-] (>= 1).
        turn: expansion angle [rad], 0 to pi/2.
        gamma: ratio of specific heats [-].
    """
    k = math.sqrt((gamma + 1.0) / (gamma - 1.0))
    hm = 0.5 * (gamma - 1.0)
    numax = prandtl_meyer_max(gamma=gamma)
    m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0)
    nu2 = prandtl_meyer_angle(m, gamma=gamma) + turn
    beyond = nu2 > numax
    z = _inverse_z(jnp.clip(jnp.where(beyond, 2.0 * numax - nu2, nu2), 1e-12, numax - _NU_MARGIN), k, hm, numax)  # 1 / M2
    t2 = z / jnp.sqrt(z * z + hm)  # a2/a0 = 1 / sqrt(1 + hm M2^2)
    t1 = 1.0 / jnp.sqrt(1.0 + hm * m * m)
    return jnp.where(beyond, -t2, t2) / t1


def prandtl_meyer_fit_rows(machs, *, gamma: float = c.GAMMA_AIR):
    """Rows of the stored expansion fit at Mach numbers `machs`: the `_pressure_fit` monomial
    coefficients of F, g = 1 + s F(2 sqrt(1 - s) - 1) over s = sin(delta) in [0, 1] [-], from the
    exact expansion (`expansion_sound_speed_ratio`) at 24 nodes. The generator of
    `_prandtl_meyer_fit_table` (scripts/gen_prandtl_meyer_fit_table.py).

    Args:
        machs: Mach numbers [-] (> 1), shape (n,).
        gamma: ratio of specific heats [-].

    Returns:
        Array (n, 9) [-].
    """
    machs = jnp.asarray(machs, float)
    s_nodes = fit_node_sines(jnp.ones_like(machs), nodes=_FIT_NODES)
    turn = jnp.arctan(s_nodes / jnp.sqrt((1.0 - s_nodes) * (1.0 + s_nodes)))  # arcsin (s_nodes < 1)
    g = expansion_sound_speed_ratio(machs[:, None], turn, gamma=gamma)
    return fit_coefficients(g - 1.0, s_nodes, degree=_FIT_DEGREE)


def prandtl_meyer_fit_machs() -> np.ndarray:
    """The Mach numbers of the stored expansion-fit rows [-] (`PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE`)."""
    a, b, n = PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE
    return 1.0 + np.exp(np.linspace(a, b, n))


class PrandtlMeyer(AbstractPressureModel):
    """Prandtl-Meyer expansion from the free stream for leeward panels (sin(delta) < 0); final.

    Cp = 2/(g M^2) (max(g2, 0)^7 - 1) with g2 = a2/a1 the stored fit of the module docstring, 0 on
    windward panels. Per panel: one square root (shared with the windward model in
    `ComponentPressureModel`), a Horner sum of degree 8 in that root (`_pressure_fit.root_monomials`),
    a clamp that gives the vacuum Cp = -2/(g M^2) exactly, and four products: with r = (2/(g M^2))^(1/7)
    folded into the coefficients, Cp = max(r g2, 0)^7 - r^7. Within 6e-6 of the exact expansion at
    Mach 2-30 (tests/test_exact_gas_dynamics.py). Values and gradients are finite everywhere,
    including delta = 0, the vacuum limit and 90 deg. The stored fit is for gamma = 1.4.

    The per-condition term is (-r F coefficients, r, 2/(g M^2)) [-].

    Example:
        >>> round(float(PrandtlMeyer()(-math.sin(math.radians(10.0)), 2.0)), 5)
        -0.16144
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """(-r F coefficients, r, 2/(g M^2)) [-] per condition (stored rows interpolated in log(M - 1))."""
        if gamma != c.GAMMA_AIR:
            raise ValueError("the stored Prandtl-Meyer fit is for gamma = 1.4 (regenerate it for another gamma)")
        from ._prandtl_meyer_fit_table import LOG_MACH_MINUS_ONE, ROWS  # lazy: generated by scripts/gen_prandtl_meyer_fit_table.py

        m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0)
        if jnp.dtype(m.dtype) == jnp.float64:  # Horner in the root (`fit_evaluate_root`)
            coef = interpolate_stored_rows(root_monomials(np.asarray(ROWS)), LOG_MACH_MINUS_ONE, m, n_coef=0)
        else:  # Chebyshev in v = 2 w - 1
            coef = interpolate_stored_rows(ROWS, LOG_MACH_MINUS_ONE, m, n_coef=len(ROWS[0]))
        q = 2.0 / (gamma * m * m)
        r = q ** (1.0 / _PRESSURE_EXPONENT)
        # negated: the panel's s = sin(delta) < 0 is minus the expansion sine, so r g2 = r + s (-r F)
        return (-r[..., None] * coef, r, q)

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] (expansion where negative) and the per-condition term."""
        return self.cp_from_root(sin_delta, term, jnp.sqrt(self.root_argument(sin_delta, term)))

    def root_argument(self, sin_delta, term):
        """w^2 = 1 - sin(expansion angle) = 1 + sin(delta) [-], kept >= 1e-30 (`fit_root_argument`)."""
        return fit_root_argument(-jnp.asarray(sin_delta), 1.0, 1.0)

    def cp_from_root(self, sin_delta, term, root):
        """Cp [-] given root = sqrt(`root_argument`) [-]."""
        coef, r, q = term
        s = jnp.asarray(sin_delta)
        g = r + fit_evaluate_root(s, coef, root)  # r a2/a1, negative beyond the vacuum
        g = jnp.where(g > 0.0, g, 0.0)  # a select: cheaper than jnp.maximum (which propagates NaN)
        return jnp.where(s < 0.0, _power(g, _PRESSURE_EXPONENT) - q, 0.0)
