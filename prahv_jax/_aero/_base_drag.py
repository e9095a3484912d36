"""Base pressure and base drag (paper Eq. 4, sign and area ratio per SPEC section 2).

Cp0 = (0.771 (1 - 0.011 M^2)^3.5 - 1.43) / M^2 for M <= 9.5, and the vacuum value
-1 / (gamma M^2 / 2) above. The base drag coefficient on S_ref is CA_base = -Cp0 S_base / S_ref
(positive); the paper's "CA = CA,w + Cp0" drops the sign and the area ratio.
"""

from __future__ import annotations

import jax.numpy as jnp

from .. import constants as c
from .._custom_types import Array, ArrayLike, Float


def base_pressure_coefficient(mach: Float[ArrayLike, "*batch"], *, gamma: float = c.GAMMA_AIR) -> Float[Array, "*batch"]:
    """Base pressure coefficient Cp0 [-] (paper Eq. 4), negative.

    Args:
        mach: free-stream Mach number [-] (the API accepts >= 1.5; values below 1 are evaluated
            at 1).
        gamma: ratio of specific heats [-].

    Returns:
        Cp0 [-]. The two branches differ by 0.1% at the Mach 9.5 switch.

    Example:
        >>> round(float(base_pressure_coefficient(20.0)), 6)  # vacuum: -2 / (1.4 * 400)
        -0.003571
    """
    m = jnp.asarray(mach)
    m = jnp.where(m >= 1.0, m, 1.0)
    a, b, p, d = c.BASE_PRESSURE_COEFFS
    low = m <= c.BASE_PRESSURE_SWITCH_MACH
    m_lo = jnp.where(low, m, c.BASE_PRESSURE_SWITCH_MACH)  # (1 - b M^2) < 0 above M = 9.53
    m2_lo = m_lo * m_lo
    cp_low = (a * (1.0 - b * m2_lo) ** p - d) / m2_lo
    cp_high = -2.0 / (gamma * m * m)
    return jnp.where(low, cp_low, cp_high)


def base_drag_coefficient(
    mach: Float[ArrayLike, "*batch"],
    s_base: Float[ArrayLike, ""],
    s_ref: Float[ArrayLike, ""],
    *,
    gamma: float = c.GAMMA_AIR,
) -> Float[Array, "*batch"]:
    """Base drag coefficient CA_base = -Cp0 S_base / S_ref [-] (positive, on S_ref).

    Args:
        mach: free-stream Mach number [-].
        s_base: base area [m^2].
        s_ref: reference area [m^2].
        gamma: ratio of specific heats [-].

    Example:
        >>> round(float(base_drag_coefficient(20.0, 1.0, 1.0)), 6)
        0.003571
    """
    return -base_pressure_coefficient(mach, gamma=gamma) * (s_base / s_ref)
