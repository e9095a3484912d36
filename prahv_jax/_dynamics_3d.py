r"""Point-mass flight over a spherical, optionally rotating Earth (three translational degrees of freedom).

State ``[h [m], lon [rad], lat [rad], v [m/s], gamma [rad], psi [rad]]``: altitude, longitude,
latitude, Earth-relative speed, flight-path angle (positive up) and heading (azimuth of the
velocity, clockwise from north: psi = 90 deg flies east). Controls: the aerodynamic forces
(lift and drag accelerations) and the bank angle sigma (lift rotated about the velocity; positive
turns right for psi increasing). With ``r = R + h`` and the Earth's rotation rate Omega
(Vinh, Busemann & Culp, *Hypersonic and Planetary Entry Flight Mechanics*, 1980; Lu,
J. Guid. Control Dyn. 31(4), 2008, Eq. 1-6):

.. math::
    \dot h &= v \sin\gamma, \quad
    \dot\lambda = \frac{v\cos\gamma\sin\psi}{r\cos\phi}, \quad
    \dot\phi = \frac{v\cos\gamma\cos\psi}{r} \\
    \dot v &= -D - g\sin\gamma + \Omega^2 r\cos\phi(\sin\gamma\cos\phi - \cos\gamma\sin\phi\cos\psi) \\
    v\dot\gamma &= L\cos\sigma - (g - v^2/r)\cos\gamma + 2\Omega v\cos\phi\sin\psi
        + \Omega^2 r\cos\phi(\cos\gamma\cos\phi + \sin\gamma\cos\psi\sin\phi) \\
    v\dot\psi &= \frac{L\sin\sigma}{\cos\gamma} + \frac{v^2}{r}\cos\gamma\sin\psi\tan\phi
        - 2\Omega v(\tan\gamma\cos\psi\cos\phi - \sin\phi)
        + \frac{\Omega^2 r}{\cos\gamma}\sin\psi\sin\phi\cos\phi

Betts' Space Shuttle re-entry (Practical Methods for Optimal Control, 2nd ed., sec. 6.1) is this
system with Omega = 0 and inverse-square gravity; the 3-D PRAHV glide uses it with the vehicle's
trimmed aerodynamics (`prahv_jax._trajectory._glide_3d`). The singularities (v = 0, cos gamma = 0,
cos phi = 0: vertical flight or a pole) are guarded so values and gradients stay finite.
"""

from __future__ import annotations

import jax.numpy as jnp

from ._custom_types import Array, ArrayLike, Float

STATE_NAMES_3D: tuple[str, ...] = ("h", "lon", "lat", "v", "gamma", "psi")
"""Order of the 3-DOF state vector."""
STATE_UNITS_3D: tuple[str, ...] = ("m", "rad", "rad", "m/s", "rad", "rad")
"""SI units of the 3-DOF state vector."""


def _safe_denominator(x, eps):
    """x with |x| raised to at least eps (sign kept), so a division by it stays finite (double where)."""
    return jnp.where(jnp.abs(x) > eps, x, jnp.where(x >= 0, eps, -eps))


def spherical_point_mass_rates(
    state: Float[Array, "6"],
    lift: Float[ArrayLike, ""],
    drag: Float[ArrayLike, ""],
    bank: Float[ArrayLike, ""],
    gravity: Float[ArrayLike, ""],
    *,
    planet_radius: float,
    rotation_rate: float | Float[ArrayLike, ""] = 0.0,
) -> Float[Array, "6"]:
    """Time derivative of the 3-DOF state over a spherical (rotating) planet (module docstring).

    Args:
        state: [h [m], lon [rad], lat [rad], v [m/s], gamma [rad], psi [rad]].
        lift: lift per unit mass L / m [m/s^2].
        drag: drag per unit mass D / m [m/s^2].
        bank: bank angle sigma [rad].
        gravity: gravitational acceleration at the altitude [m/s^2].
        planet_radius: R [m] (r = R + h).
        rotation_rate: Omega [rad/s] (0: non-rotating).

    Returns:
        [h_dot [m/s], lon_dot [rad/s], lat_dot [rad/s], v_dot [m/s^2], gamma_dot [rad/s],
        psi_dot [rad/s]].

    Example:
        >>> import jax.numpy as jnp
        >>> x = jnp.array([30e3, 0.0, 0.0, 3000.0, 0.0, jnp.pi / 2])
        >>> d = spherical_point_mass_rates(x, 0.0, 0.0, 0.0, 9.7, planet_radius=6.371e6)
        >>> round(float(d[1] * (6.371e6 + 30e3)), 6)  # eastward along the equator at 3 km/s
        3000.0
    """
    h, lat, v, gamma, psi = state[0], state[2], state[3], state[4], state[5]
    om = rotation_rate
    r = planet_radius + h
    sg, cg = jnp.sin(gamma), jnp.cos(gamma)
    sp, cp = jnp.sin(psi), jnp.cos(psi)
    sl, cl = jnp.sin(lat), jnp.cos(lat)
    cl_s = _safe_denominator(cl, 1e-9)
    cg_s = _safe_denominator(cg, 1e-9)
    v_s = _safe_denominator(v, 1e-6)
    hdot = v * sg
    londot = v * cg * sp / (r * cl_s)
    latdot = v * cg * cp / r
    vdot = -drag - gravity * sg + om**2 * r * cl * (sg * cl - cg * sl * cp)
    gdot = (lift * jnp.cos(bank) - (gravity - v**2 / r) * cg + 2.0 * om * v * cl * sp
            + om**2 * r * cl * (cg * cl + sg * cp * sl)) / v_s
    psidot = (lift * jnp.sin(bank) / cg_s + v**2 / r * cg * sp * sl / cl_s - 2.0 * om * v * (sg / cg_s * cp * cl - sl)
              + om**2 * r / cg_s * sp * sl * cl) / v_s
    return jnp.stack([hdot, londot, latdot, vdot, gdot, psidot])


def great_circle_coordinates(
    lon: Float[ArrayLike, "*b"],
    lat: Float[ArrayLike, "*b"],
    *,
    lon0: float | Float[ArrayLike, ""] = 0.0,
    lat0: float | Float[ArrayLike, ""] = 0.0,
    heading0: float | Float[ArrayLike, ""] = 0.5 * jnp.pi,
) -> tuple[Array, Array]:
    """Down-range and cross-range angles [rad] of a point relative to a start point and heading.

    The reference great circle leaves (lon0, lat0) with heading ``heading0``; the cross-range
    angle is the point's angular distance from that circle (positive to the left of the initial
    heading: north for an eastward start), the down-range angle is the angle along it to the foot
    of the perpendicular. Multiply by the planet radius for metres.
    For the default start (equator, heading east) they are exactly (lon, lat).

    Args:
        lon, lat: point [rad].
        lon0, lat0: start point [rad].
        heading0: initial heading [rad] clockwise from north.

    Returns:
        (downrange [rad], crossrange [rad]); crossrange positive towards the left of the heading
        (north for an eastward start).

    Example:
        >>> d, c = great_circle_coordinates(0.1, 0.05)
        >>> round(float(d), 6), round(float(c), 6)
        (0.1, 0.05)
    """
    def unit(lo, la):
        return jnp.stack([jnp.cos(la) * jnp.cos(lo), jnp.cos(la) * jnp.sin(lo), jnp.sin(la)], axis=-1)

    e1 = unit(lon0, lat0)
    east = jnp.stack([-jnp.sin(lon0), jnp.cos(lon0), jnp.zeros_like(jnp.asarray(lon0, float))], axis=-1)
    north = jnp.stack([-jnp.sin(lat0) * jnp.cos(lon0), -jnp.sin(lat0) * jnp.sin(lon0), jnp.cos(lat0)], axis=-1)
    e2 = jnp.sin(heading0) * east + jnp.cos(heading0) * north
    n = jnp.cross(e1, e2)
    p = unit(lon, lat)
    cross = jnp.arcsin(jnp.clip(jnp.sum(p * n, axis=-1), -1.0 + 1e-15, 1.0 - 1e-15))
    down = jnp.arctan2(jnp.sum(p * e2, axis=-1), jnp.sum(p * e1, axis=-1))
    return down, cross
