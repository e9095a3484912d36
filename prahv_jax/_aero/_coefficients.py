"""Wind-axis coefficients from the panel sums (paper Eq. 7) and their result pytree.

    CA = CA_w + CA_base
    CD = CA cos(alpha) + CN sin(alpha) + CDf
    CL = -CA sin(alpha) + CN cos(alpha)
    Cm = M / (qbar S_ref L_ref) about the centre of mass (x_cg, 0, z_cg), nose-up positive.

The base force acts along the axis through the base centre (z = 0), so it adds -CA_base z_cg /
L_ref to Cm; friction is added to CD only, like the paper.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from .._custom_types import Array, ArrayLike, Float


class PanelCoefficients(eqx.Module):
    """Full panel-model result; every coefficient has the condition batch's shape.

    Attributes:
        CL: lift coefficient [-] (on s_ref).
        CD: drag coefficient [-] including base drag and friction.
        Cm: pitching moment about the centre of mass [-] (on s_ref l_ref), nose-up positive.
        CN: normal force coefficient [-] (body z, up positive).
        CA: axial force coefficient [-] (body x, aft positive), pressure plus base drag.
        CA_base: base drag coefficient [-] (positive), part of CA.
        CD_friction: friction drag coefficient [-], part of CD.
        s_ref: reference area [m^2].
        l_ref: reference length [m].
    """

    CL: Float[Array, "*batch"]
    CD: Float[Array, "*batch"]
    Cm: Float[Array, "*batch"]
    CN: Float[Array, "*batch"]
    CA: Float[Array, "*batch"]
    CA_base: Float[Array, "*batch"]
    CD_friction: Float[Array, "*batch"]
    s_ref: Float[ArrayLike, ""]
    l_ref: Float[ArrayLike, ""]

    def as_dict(self) -> dict:
        """Coefficients as a plain dict (names as in the CLI output)."""
        return {
            "CL": self.CL, "CD": self.CD, "Cm": self.Cm, "CN": self.CN, "CA": self.CA,
            "CA_base": self.CA_base, "CD_friction": self.CD_friction,
            "S_ref_m2": self.s_ref, "L_ref_m": self.l_ref,
        }


def wind_axis_coefficients(
    alpha: Float[ArrayLike, "*batch"],
    ca_pressure: Float[ArrayLike, "*batch"],
    cn: Float[ArrayLike, "*batch"],
    cm_pressure: Float[ArrayLike, "*batch"],
    ca_base: Float[ArrayLike, "*batch"],
    cd_friction: Float[ArrayLike, "*batch"],
    *,
    z_cg: Float[ArrayLike, ""],
    s_ref: Float[ArrayLike, ""],
    l_ref: Float[ArrayLike, ""],
) -> PanelCoefficients:
    """Assemble Eq. 7.

    Args:
        alpha: angle of attack [rad].
        ca_pressure: pressure axial force coefficient CA_w [-].
        cn: normal force coefficient [-].
        cm_pressure: pressure moment coefficient about the c.g. [-].
        ca_base: base drag coefficient [-].
        cd_friction: friction drag coefficient [-].
        z_cg: c.g. height [m].
        s_ref: reference area [m^2].
        l_ref: reference length [m].

    Example:
        >>> r = wind_axis_coefficients(0.0, 0.1, 0.0, 0.0, 0.02, 0.01, z_cg=0.0, s_ref=1.0, l_ref=1.0)
        >>> round(float(r.CD), 6)
        0.13
    """
    a = jnp.asarray(alpha)
    ca = jnp.asarray(ca_pressure) + ca_base
    cn = jnp.asarray(cn)
    ca_b = jnp.broadcast_to(jnp.asarray(ca_base), ca.shape)
    cdf = jnp.broadcast_to(jnp.asarray(cd_friction), ca.shape)
    cos_a, sin_a = jnp.cos(a), jnp.sin(a)
    cd = ca * cos_a + cn * sin_a + cdf
    cl = -ca * sin_a + cn * cos_a
    cm = jnp.asarray(cm_pressure) - ca_b * z_cg / l_ref
    shape = jnp.broadcast_shapes(cd.shape, cl.shape, cm.shape)
    b = lambda x: jnp.broadcast_to(x, shape)  # noqa: E731
    return PanelCoefficients(
        CL=b(cl), CD=b(cd), Cm=b(cm), CN=b(cn), CA=b(ca), CA_base=b(ca_b), CD_friction=b(cdf),
        s_ref=s_ref, l_ref=l_ref,
    )
