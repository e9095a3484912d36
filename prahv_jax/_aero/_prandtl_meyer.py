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

`PrandtlMeyer` never runs the inverse at run time. Per condition, Cp(s) of the expansion through
the angle delta (s = sin(delta)) is smooth on [0, s_end], s_end the sine of the turning angle to
vacuum (or 1 when the vacuum lies beyond 90 deg), and is fitted as Cp = s F(x), x = s / s_end, F a
polynomial of degree 6 in x itself. No square root is needed: up to the vacuum Cp is an analytic
function of s (Cp + 2/(g M^2) ~ (nu_max - nu)^7 there, analytic in s through s_end), and where
s_end = 1 (Mach < 2.55) the arcsin branch point at s = 1 enters only through dCp/d(delta) ~
(nu_max - nu)^6, small at 90 deg of turning. The coefficients minimise the relative error at 16
Chebyshev nodes in x (least squares weighted by 1 / Cp, `prandtl_meyer_fit_rows`). The fit's design
accuracy is 1e-4, a tenth of issue 17's 0.1 % bar (the coordinator's decision: the last digit traded
for speed, benchmarks/README.md); measured with the interpolation in Mach, on 601 Mach numbers of
2-30 and 0.01-90 deg of turning, it holds 2.0e-5 (worst near Mach 6; 1.7e-4 at Mach 1.5, where
Cp ~ s^(2/3) approaches Mach 1). The rows (coefficients and s_end) are stored at 193 Mach
numbers (`_prandtl_meyer_fit_table`, generated offline by `prandtl_meyer_fit_rows` with the exact
inverse above) and interpolated per condition like the cone fit (`_pressure_fit.interpolate_stored_rows`);
s_end(M) joins 1 with zero slope at nu(M) = nu_max - 90 deg (Mach 2.55), which the denser grid
(half the cone's spacing) resolves. Per condition the coefficients are turned into monomials of
the panel's sin(delta) (negative on the lee), so per panel the expansion costs a Horner sum of
degree 6 in sin(delta), one product and two selects (vacuum, windward side); it shares nothing
with the windward model. In float32 F stays a Chebyshev series in 2 x - 1 (Clenshaw).
Measured alternatives: the same fit in w = sqrt(1 - s / s_end) (the previous form, its square root
shared with the windward model) needs degree 9 for 1e-4 (2.3e-4 with degree 8 at Mach 20-30, where
the hypersonic expansion bends Cp(s) over a scale 1/M that a polynomial in s follows better; degree
10 in w held 6.5e-6, degree 7 in s holds 4e-6, degree 5 in s misses with 2e-4); fitting the sound-speed ratio a2/a1 over the
whole lee needs degree 8 and the 7th power (five more operations per panel).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .._custom_types import Array, ArrayLike, Float
from ._pressure import AbstractPressureModel
from ._pressure_fit import fit_evaluate_root, interpolate_stored_rows, root_monomials

_HALL = (1.3604, 0.0962, -0.5127, -0.6722, -0.3278)  # A, B, C, D, E of Hall (1975), g = 1.4
_NU_MARGIN = 1e-9  # [rad] the inverse is evaluated below nu_max - _NU_MARGIN
_FIT_DEGREE, _FIT_NODES = 6, 16  # stored fit of Cp / s in x = s / s_end (relative least squares on 16 nodes)
PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE: tuple[float, float, int] = (math.log(0.15), math.log(59.0), 193)
"""Grid of the stored expansion fit: (first, last, count) of log(M - 1), uniform (Mach 1.15 to 60)."""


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


def expansion_pressure_coefficient(mach, turn, *, gamma: float = c.GAMMA_AIR):
    """Exact Cp [-] of the isentropic expansion of the free stream at `mach` through `turn` [rad]
    (two Halley steps of the inverse; the vacuum value -2/(g M^2) where nu(M) + turn >= nu_max).

    Args:
        mach: free-stream Mach number [-] (>= 1).
        turn: expansion angle [rad] (>= 0).
        gamma: ratio of specific heats [-].
    """
    k = math.sqrt((gamma + 1.0) / (gamma - 1.0))
    hm = 0.5 * (gamma - 1.0)
    numax = prandtl_meyer_max(gamma=gamma)
    m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0)
    nu2 = prandtl_meyer_angle(m, gamma=gamma) + turn
    z2 = _inverse_z(jnp.clip(nu2, 1e-12, numax - _NU_MARGIN), k, hm, numax) ** 2  # 1 / M2^2
    # (1 + hm M^2) / (1 + hm M2^2) = (1 + hm M^2) z2 / (z2 + hm)
    ratio = _power((1.0 + hm * m * m) * z2 / (z2 + hm), gamma / (gamma - 1.0))
    q = 2.0 / (gamma * m * m)
    return jnp.where(nu2 < numax - _NU_MARGIN, q * (ratio - 1.0), -q)


def prandtl_meyer_vacuum_sine(mach, *, gamma: float = c.GAMMA_AIR):
    """s_end [-]: the sine of the turning angle to vacuum, or 1 when it exceeds 90 deg.

    Args:
        mach: free-stream Mach number [-].
        gamma: ratio of specific heats [-].
    """
    room = prandtl_meyer_max(gamma=gamma) - prandtl_meyer_angle(jnp.maximum(jnp.asarray(mach, float), 1.0), gamma=gamma)
    return jnp.where(room < 0.5 * math.pi, jnp.sin(jnp.minimum(room, 0.5 * math.pi)), 1.0)


def prandtl_meyer_fit_rows(machs, *, gamma: float = c.GAMMA_AIR):
    """Rows of the stored expansion fit at Mach numbers `machs`: the monomial coefficients in
    v = 2 x - 1 of F in Cp = s F(x), x = s / s_end, s = sin(delta) in [0, s_end], and s_end
    (`prandtl_meyer_vacuum_sine`) [-]. F minimises the relative error sum_j (s_j F(x_j) / Cp_j - 1)^2
    at 16 Chebyshev nodes x_j of (0, 1), Cp_j from the exact expansion (`expansion_pressure_coefficient`).
    The generator of `_prandtl_meyer_fit_table` (scripts/gen_prandtl_meyer_fit_table.py; host, numpy).

    Args:
        machs: Mach numbers [-] (> 1), shape (n,).
        gamma: ratio of specific heats [-].

    Returns:
        Array (n, 8) [-].
    """
    machs = np.asarray(machs, float)
    s_end = np.asarray(prandtl_meyer_vacuum_sine(machs, gamma=gamma))
    x = 0.5 * (1.0 - np.cos(np.pi * (np.arange(_FIT_NODES) + 0.5) / _FIT_NODES))
    s_nodes = s_end[:, None] * x
    turn = np.arctan(s_nodes / np.sqrt((1.0 - s_nodes) * (1.0 + s_nodes)))  # arcsin (s_nodes < 1)
    f_nodes = np.asarray(expansion_pressure_coefficient(machs[:, None], turn, gamma=gamma)) / s_nodes
    cheb = np.polynomial.chebyshev.chebvander(2.0 * x - 1.0, _FIT_DEGREE)
    rows = []
    for f in f_nodes:  # relative error: the rows of the least-squares system divided by F_j
        coef, *_ = np.linalg.lstsq(cheb / f[:, None], np.ones_like(f), rcond=None)
        rows.append(np.polynomial.chebyshev.cheb2poly(coef))
    return np.concatenate([np.asarray(rows), s_end[:, None]], axis=-1)


def prandtl_meyer_fit_machs() -> np.ndarray:
    """The Mach numbers of the stored expansion-fit rows [-] (`PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE`)."""
    a, b, n = PRANDTL_MEYER_FIT_LOG_MACH_MINUS_ONE
    return 1.0 + np.exp(np.linspace(a, b, n))


class PrandtlMeyer(AbstractPressureModel):
    """Prandtl-Meyer expansion from the free stream for leeward panels (sin(delta) < 0); final.

    Cp of the isentropic expansion through -delta (vacuum Cp = -2/(g M^2) beyond nu_max) from the
    stored fit of the module docstring, 0 on windward panels (combine with a windward model through
    `ComponentPressureModel`). Within 2.0e-5 of the exact expansion at Mach 2-30 (the fit's design
    accuracy is 1e-4, tests/test_exact_gas_dynamics.py). Values and gradients are finite everywhere,
    including delta = 0, the vacuum limit and 90 deg. The stored fit is for gamma = 1.4.

    The per-condition term is (G coefficients, -s_end, -1 / s_end, 2/(g M^2)) [-], Cp = s G(s) on
    the lee: G in monomials of s = sin(delta) in float64, minus the Chebyshev series of F in
    2 x - 1 (x = -s / s_end) in float32.

    Example:
        >>> round(float(PrandtlMeyer()(-math.sin(math.radians(10.0)), 2.0)), 5)
        -0.16144
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """(G coefficients, -s_end, -1 / s_end, 2/(g M^2)) [-] per condition (stored rows interpolated in log(M - 1))."""
        if gamma != c.GAMMA_AIR:
            raise ValueError("the stored Prandtl-Meyer fit is for gamma = 1.4 (regenerate it for another gamma)")
        from ._prandtl_meyer_fit_table import LOG_MACH_MINUS_ONE, ROWS  # lazy: generated by scripts/gen_prandtl_meyer_fit_table.py

        m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0)
        rows, n_coef = np.asarray(ROWS), len(ROWS[0]) - 1
        if jnp.dtype(m.dtype) == jnp.float64:  # monomials in x = expansion sine / s_end, then in s
            rows = np.concatenate([root_monomials(rows[:, :n_coef]), rows[:, n_coef:]], axis=1)
            row = interpolate_stored_rows(rows, LOG_MACH_MINUS_ONE, m, n_coef=0)
        else:  # Chebyshev in v = 2 x - 1
            row = interpolate_stored_rows(rows, LOG_MACH_MINUS_ONE, m, n_coef=n_coef)
        neg_inv_end = -1.0 / row[..., n_coef]
        coef = -row[..., :n_coef]  # Cp = (-expansion sine) (-F): the panel's s is minus the expansion sine
        if jnp.dtype(m.dtype) == jnp.float64:  # x^k = (s (-1 / s_end))^k
            power, scaled = jnp.ones_like(neg_inv_end), []
            for k in range(n_coef):
                scaled.append(coef[..., k] * power)
                power = power * neg_inv_end
            coef = jnp.stack(scaled, axis=-1)
        return (coef, -row[..., n_coef], neg_inv_end, 2.0 / (gamma * m * m))

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] (expansion where negative) and the per-condition term: s G(s)
        by Horner's rule in s (float64; Clenshaw in 2 x - 1 in float32), -2/(g M^2) beyond the vacuum."""
        coef, neg_end, neg_inv_end, q = term
        s = jnp.asarray(sin_delta)
        cp = fit_evaluate_root(s, coef, s if jnp.dtype(coef.dtype) == jnp.float64 else s * neg_inv_end)
        return jnp.where(s < 0.0, jnp.where(s > neg_end, cp, -q), 0.0)
