"""The body-of-revolution profile r(x) of the PRAHV body (paper Fig. 2, SPEC section 1).

Four parts along x: a spherical tip of radius Rn joined tangentially to the power-law nose, the
power-law nose up to (L1, R1), a frustum to (L2, R2) and a cylinder to the flat base at L3.

How the tip is placed. A sphere of radius Rn centred on the axis touches the power law
``r = R1 (xi / Lp)^n`` (xi measured from the power law's apex) where the curve's normal meets the
axis at distance Rn:

    r(xi_t) * sqrt(1 + r'(xi_t)^2) = Rn,      centre  xi_c = xi_t + r(xi_t) r'(xi_t).

The blunted body then starts at the sphere's front, a few millimetres behind the apex (9.0 mm
at n = 0.75). To keep the paper's stations (the real tip at x = 0, the nose ending at
(L1, R1), the base at L3, overall length L3 = 7.2 m), the power law's apex is moved ahead of
the tip to x0 < 0 and stretched to reach R1 at L1:

    r(x) = R1 ((x - x0) / (L1 - x0))^n   on  x_t <= x <= L1,

with x0 fixed by "the sphere's front is at x = 0" (a fixed point, solved by iteration; the
tangency by bisection in log(xi); then one Newton step on both conditions with the live
parameters, which carries the exact implicit derivative). The stretch is ~1 % of L1. For n > 1/2, r sqrt(1 + r'^2) grows monotonically with
xi, so the tangency is unique; at n <= 1/2 the tip is blunter than the sphere and none exists
(the supported range is n in [0.55, 1], constants.NOSE_EXPONENT_MIN).

Gradient safety: the power law is only evaluated at xi >= xi_t > 0 (via exp(n log xi)), the cap
through a guarded square root, so values and gradients stay finite, tip included.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, ArrayLike, Float, Scalar
from .._safe_math import safe_sqrt
from ._parameters import GeometryParams

_BISECTION_STEPS = 110
_FIXED_POINT_STEPS = 16
_POWER_LAW_CLUSTERING = 1.5  # xi = xi_t + (Lp - xi_t) t^p: stations cluster at the nose.


class NoseShape(NamedTuple):
    """The blunted power-law nose, solved from the parameters (all [m] or [rad]).

    Attributes:
        x0: station of the power law's (virtual) apex, <= 0 [m].
        lp: power-law length scale L1 - x0 [m].
        xi_t: tangency point measured from the apex [m].
        x_t: tangency station x0 + xi_t [m].
        r_t: radius at the tangency point [m].
        slope_t: dr/dx at the tangency point [-].
        x_c: station of the sphere's centre (= Rn once the tip sits at x = 0) [m].
        theta_t: cap half-angle, between -x and the centre-to-tangency direction [rad].
    """

    x0: Scalar
    lp: Scalar
    xi_t: Scalar
    x_t: Scalar
    r_t: Scalar
    slope_t: Scalar
    x_c: Scalar
    theta_t: Scalar


def _log_f(u, n, R1, Rn, log_lp):
    """log(r sqrt(1 + r'^2) / Rn) at xi = exp(u) for the power law R1 (xi/Lp)^n."""
    log_r = jnp.log(R1) + n * (u - log_lp)
    q = n * jnp.exp(log_r - u)  # r' = n r / xi
    return log_r + 0.5 * jnp.log1p(q * q) - jnp.log(Rn)


def _tangency_log_xi(n, R1, Rn, lp):
    """Solve r sqrt(1 + r'^2) = Rn for u = log(xi) by bisection (host of the fixed point; no gradient)."""
    log_lp = jnp.log(lp)

    def body(_, bracket):
        lo, hi = bracket
        mid = 0.5 * (lo + hi)
        pos = _log_f(mid, n, R1, Rn, log_lp) > 0.0
        return jnp.where(pos, lo, mid), jnp.where(pos, mid, hi)

    lo, hi = jax.lax.fori_loop(0, _BISECTION_STEPS, body, (log_lp - 60.0, log_lp))
    return 0.5 * (lo + hi)


def _residual(z, n, R1, Rn, L1):
    """Tangency and tip-at-origin conditions for z = (x0, log xi_t)."""
    x0, u = z[0], z[1]
    log_lp = jnp.log(L1 - x0)
    xi = jnp.exp(u)
    r = R1 * jnp.exp(n * (u - log_lp))
    return jnp.stack([_log_f(u, n, R1, Rn, log_lp), x0 + xi + n * r * r / xi - Rn])


@jax.jit
def nose_shape(params: GeometryParams) -> NoseShape:
    """Solve the tangent spherical tip and the apex shift of the power-law nose.

    Args:
        params: the geometry.

    Returns:
        The `NoseShape` [m, rad]; differentiable in the parameters.

    Example:
        >>> s = nose_shape(GeometryParams())
        >>> float(s.x_c)  # the sphere's centre sits at Rn: the tip is at x = 0
        0.0136...
    """
    n, R1, Rn, L1 = (jnp.asarray(a, dtype=float) for a in (params.n, params.R1, params.Rn, params.L1))
    ns, R1s, Rns, L1s = (jax.lax.stop_gradient(a) for a in (n, R1, Rn, L1))

    def step(_, z):  # fixed point on x0; contraction factor 0.01 (n = 0.75) to 0.2 (n = 1)
        u = _tangency_log_xi(ns, R1s, Rns, L1s - z[0])
        xi = jnp.exp(u)
        r = R1s * jnp.exp(ns * (u - jnp.log(L1s - z[0])))
        return jnp.stack([-(xi + ns * r * r / xi - Rns), u])

    z = jax.lax.fori_loop(0, _FIXED_POINT_STEPS, step, jnp.zeros(2, dtype=L1.dtype))
    z = jax.lax.stop_gradient(z)
    # One Newton step on the full system with live parameters: at the converged root its
    # derivative is the exact implicit derivative -J^-1 dF/dp, and no loop is differentiated.
    jac = jax.jacfwd(_residual)(z, n, R1, Rn, L1)
    z = z - jnp.linalg.solve(jac, _residual(z, n, R1, Rn, L1))
    x0, u = z[0], z[1]
    lp = L1 - x0
    xi = jnp.exp(u)
    r = R1 * jnp.exp(n * (u - jnp.log(lp)))
    slope = n * r / xi
    x_c = x0 + xi + r * slope
    return NoseShape(
        x0=x0, lp=lp, xi_t=xi, x_t=x0 + xi, r_t=r, slope_t=slope, x_c=x_c, theta_t=jnp.arctan2(1.0, slope)
    )


@jax.jit
def profile_radius(params: GeometryParams, x: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:
    """Radius r(x) of the body of revolution [m] at stations `x` [m]; 0 outside [0, L3].

    Args:
        params: the geometry.
        x: axial stations [m].

    Returns:
        The radius [m], same shape as `x`; differentiable in `x` (except at the part joints,
        where it is continuous with a one-sided slope) and in the parameters.

    Example:
        >>> import jax.numpy as jnp
        >>> print(profile_radius(GeometryParams(), jnp.array([0.8856, 5.0])))  # R1, R2
        [0.243  0.4903]
    """
    s = nose_shape(params)
    x = jnp.asarray(x, dtype=float)
    R1, R2, Rn = params.R1, params.R2, params.Rn
    cap = safe_sqrt(Rn**2 - (x - s.x_c) ** 2)
    xi = x - s.x0
    xi_safe = jnp.where(xi > s.xi_t, xi, s.xi_t)
    power = R1 * jnp.exp(params.n * (jnp.log(xi_safe) - jnp.log(s.lp)))
    frustum = R1 + (R2 - R1) * (x - params.L1) / (params.L2 - params.L1)
    r = jnp.where(x < s.x_t, cap, jnp.where(x <= params.L1, power, jnp.where(x <= params.L2, frustum, R2)))
    return jnp.where((x >= 0.0) & (x <= params.L3), r, 0.0)


def segment_counts(n_axial: int) -> tuple[int, int, int, int]:
    """Rings per body part (cap, power-law nose, frustum, cylinder) for `n_axial` rings.

    Straight parts need few rings (only their joints matter for a faceted surface); most go to
    the curved nose.

    Example:
        >>> segment_counts(100)
        (10, 70, 10, 10)
    """
    n_axial = int(n_axial)
    if n_axial < 8:
        raise ValueError(f"n_axial must be >= 8, got {n_axial}")
    n_cap = max(2, n_axial // 10)
    n_frustum = max(2, n_axial // 10)
    n_cyl = max(2, n_axial // 10)
    return n_cap, n_axial - n_cap - n_frustum - n_cyl, n_frustum, n_cyl


@functools.partial(jax.jit, static_argnums=1)
def profile_stations(params: GeometryParams, n_axial: int) -> tuple[Float[Array, "ring"], Float[Array, "ring"]]:
    """Axial stations and radii of the body's rings, tip excluded (the tip is x = 0, r = 0).

    Cap rings are equally spaced in the cap angle, power-law rings follow
    xi = xi_t + (Lp - xi_t) t^1.5 (clustered at the nose), frustum and cylinder rings are equally
    spaced; the last ring is the base edge (L3, R2).

    Args:
        params: the geometry.
        n_axial: number of rings (static, >= 8).

    Returns:
        (x, r): stations [m] and radii [m], each (n_axial,), increasing in x.

    Example:
        >>> x, r = profile_stations(GeometryParams(), 30)
        >>> round(float(x[-1]), 6), round(float(r[-1]), 6)
        (7.2, 0.4903)
    """
    n_cap, n_nose, n_fr, n_cy = segment_counts(n_axial)
    s = nose_shape(params)
    th = s.theta_t * jnp.arange(1, n_cap + 1) / n_cap
    x_cap = s.x_c - params.Rn * jnp.cos(th)
    r_cap = params.Rn * jnp.sin(th)
    t = jnp.arange(1, n_nose + 1) / n_nose
    xi = s.xi_t + (s.lp - s.xi_t) * t**_POWER_LAW_CLUSTERING
    x_nose = s.x0 + xi
    r_nose = params.R1 * jnp.exp(params.n * (jnp.log(xi) - jnp.log(s.lp)))
    tf = jnp.arange(1, n_fr + 1) / n_fr
    x_fr = params.L1 + (params.L2 - params.L1) * tf
    r_fr = params.R1 + (params.R2 - params.R1) * tf
    tc = jnp.arange(1, n_cy + 1) / n_cy
    x_cy = params.L2 + (params.L3 - params.L2) * tc
    r_cy = params.R2 * jnp.ones_like(tc)
    return jnp.concatenate([x_cap, x_nose, x_fr, x_cy]), jnp.concatenate([r_cap, r_nose, r_fr, r_cy])


class BodyReference(NamedTuple):
    """Exact quantities of the smooth body of revolution (no fins).

    Attributes:
        volume: enclosed volume [m^3] (closed form).
        lateral_area: area of the curved surface, base excluded [m^2] (closed form except the
            power-law part, by composite Gauss-Legendre quadrature in log(xi), ~1e-14 relative).
        base_area: pi R2^2 [m^2].
    """

    volume: Scalar
    lateral_area: Scalar
    base_area: Scalar


@jax.jit
def body_reference(params: GeometryParams) -> BodyReference:
    """Volume, lateral area and base area of the exact body of revolution.

    Args:
        params: the geometry.

    Returns:
        A `BodyReference` [m^3, m^2]; differentiable in the parameters.

    Example:
        >>> ref = body_reference(GeometryParams())
        >>> round(float(ref.base_area), 4)
        0.7552
    """
    s = nose_shape(params)
    R1, R2, Rn, n = params.R1, params.R2, params.Rn, params.n
    pi = jnp.pi
    h_cap = Rn * (1.0 - jnp.cos(s.theta_t))
    v_cap = pi * h_cap**2 * (3.0 * Rn - h_cap) / 3.0
    a_cap = 2.0 * pi * Rn * h_cap
    v_pow = pi * R1**2 * s.lp / (2.0 * n + 1.0) * (1.0 - (s.xi_t / s.lp) ** (2.0 * n + 1.0))
    # lateral area of the power law: 2 pi int r sqrt(1 + r'^2) dxi, with xi = exp(u)
    nodes, weights = np.polynomial.legendre.leggauss(24)
    n_panels = 24
    u0, u1 = jnp.log(s.xi_t), jnp.log(s.lp)
    edges = u0 + (u1 - u0) * jnp.arange(n_panels + 1) / n_panels
    half = 0.5 * (edges[1:] - edges[:-1])
    mid = 0.5 * (edges[1:] + edges[:-1])
    u = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
    w = (half[:, None] * weights[None, :]).ravel()
    xi = jnp.exp(u)
    r = R1 * jnp.exp(n * (u - jnp.log(s.lp)))
    slope = n * r / xi
    a_pow = 2.0 * pi * jnp.sum(w * r * jnp.sqrt(1.0 + slope**2) * xi)
    h_fr = params.L2 - params.L1
    v_fr = pi * h_fr / 3.0 * (R1**2 + R1 * R2 + R2**2)
    a_fr = pi * (R1 + R2) * jnp.sqrt((R2 - R1) ** 2 + h_fr**2)
    h_cy = params.L3 - params.L2
    v_cy = pi * R2**2 * h_cy
    a_cy = 2.0 * pi * R2 * h_cy
    return BodyReference(
        volume=v_cap + v_pow + v_fr + v_cy, lateral_area=a_cap + a_pow + a_fr + a_cy, base_area=pi * jnp.asarray(R2, dtype=float) ** 2
    )
