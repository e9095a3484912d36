"""Six-degree-of-freedom rigid-body flight as a pure vector field f(t, y, args) for diffrax.

State (13, SI): y = [r (3) [m], v (3) [m/s], q_IB (4) [-], omega_B (3) [rad/s]]: position and
velocity in the Earth model's inertial frame (`AbstractEarth`), the attitude quaternion (body ->
inertial, scalar first) and the body rates p, q, r about x_b, y_b, z_b (SPEC section 7: x_b out
of the nose, y_b right, z_b down), relative to the inertial frame.

Equations (Newton and Euler about the centre of mass, inertia tensor J in body axes):

.. math::
    \\dot r = v,\\quad \\dot v = g(r) + C_{IB} F_B / m,\\quad
    \\dot q = \\tfrac12 q \\otimes [0, \\omega] + k (1 - |q|^2) q,\\quad
    \\dot\\omega = J^{-1}(M_B - \\omega \\times J\\omega).

Aerodynamics: the air-relative velocity v_air = C_BI (v - omega_E x r - wind) gives airspeed V,
alpha = atan2(w, u), beta = atan2(v, sqrt(u^2 + w^2)) (SPEC: u = V cos(alpha) cos(beta),
v = V sin(beta), w = V sin(alpha) cos(beta)); F_B = qbar S_ref [-CA, CY, -CN],
M_ref = qbar S_ref L_ref [Cl, Cm, Cn] about the aero model's reference point, moved to the centre
of mass at `cg_offset` d (body axes, from the reference point): M_B = M_ref - d x F_B.
The rates seen by the aerodynamics are relative to the air, omega - C_BI omega_E.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import equinox as eqx
import jax.numpy as jnp

from .. import constants as c
from .._atmosphere import AbstractAtmosphere, US1976
from .._custom_types import Array, ArrayLike, Float
from .._validation import check_positive
from ._aero6 import AbstractSixDofAero
from ._earth import AbstractEarth, FlatEarth, _safe_norm
from ._quaternion import euler_from_rotation, quaternion_from_euler, quaternion_from_rotation, quaternion_multiply, quaternion_rate, rotation_matrix

N_RIGID: int = 13
"""Length of the rigid-body state."""
POSITION, VELOCITY, QUATERNION, RATES = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13)
"""Slices of the rigid-body state: r [m], v [m/s], q_IB [-], omega_B [rad/s]."""


class SixDofVehicle(eqx.Module):
    """Mass properties, aerodynamics and environment of a 6-DOF vehicle.

    Attributes:
        aero: six-coefficient aero model (`AbstractSixDofAero`), with its s_ref [m^2], l_ref [m].
        mass: mass [kg].
        inertia: inertia tensor about the centre of mass, body axes [kg m^2] (3 x 3).
        cg_offset: centre of mass minus the aero moment reference point, body axes [m] (3).
        atmosphere: atmosphere model (default US1976).
        earth: Earth model (default `FlatEarth()`, the paper's).
        wind_ned: wind in local north-east-down components [m/s] (3).
        density_scale: factor on the atmosphere's density [-] (dispersions; 1 nominal).
        quaternion_gain: quaternion norm-correction gain [1/s].

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> veh = SixDofVehicle(aero=paper_six_dof_aero(), mass=900.0, inertia=jnp.diag(jnp.array([100.0, 2600.0, 2600.0])))
    """

    aero: AbstractSixDofAero
    mass: float | Float[Array, ""]
    inertia: Float[Array, "3 3"]
    cg_offset: Float[Array, "3"] = eqx.field(default_factory=lambda: jnp.zeros(3))
    atmosphere: AbstractAtmosphere = US1976()
    earth: AbstractEarth = FlatEarth()
    wind_ned: Float[Array, "3"] = eqx.field(default_factory=lambda: jnp.zeros(3))
    density_scale: float | Float[Array, ""] = 1.0
    quaternion_gain: float = c.QUATERNION_NORM_GAIN

    def __check_init__(self):
        check_positive("mass", self.mass, unit="kg")
        check_positive("density_scale", self.density_scale)


class FlightCondition(NamedTuple):
    """Air data and attitude at one state (SI, radians).

    Attributes:
        altitude [m], airspeed [m/s], alpha [rad], beta [rad], mach [-], qbar [Pa], density [kg/m^3],
        rates_air: body rates relative to the air [rad/s] (3), c_ib: C_IB [-] (3 x 3),
        euler: [roll, pitch, yaw] relative to local NED [rad] (3), v_air_body: air-relative velocity [m/s] (3).
    """

    altitude: Array
    airspeed: Array
    alpha: Array
    beta: Array
    mach: Array
    qbar: Array
    density: Array
    rates_air: Array
    c_ib: Array
    euler: Array
    v_air_body: Array


def flight_condition(y: Float[Array, "13"], vehicle: SixDofVehicle) -> FlightCondition:
    """Air data, aerodynamic angles and Euler angles of a rigid-body state.

    Args:
        y: rigid-body state (module docstring) [m, m/s, -, rad/s].
        vehicle: the `SixDofVehicle`.

    Returns:
        `FlightCondition`.

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> veh = SixDofVehicle(aero=paper_six_dof_aero(), mass=900.0, inertia=jnp.eye(3) * 1e3)
        >>> y = initial_rigid_state(veh.earth, altitude=30e3, airspeed=3000.0, alpha=0.02)
        >>> round(float(flight_condition(y, veh).alpha), 6)
        0.02
    """
    r, v, q, w = y[POSITION], y[VELOCITY], y[QUATERNION], y[RATES]
    earth = vehicle.earth
    c_ib = rotation_matrix(q)
    h = earth.altitude(r)
    v_air = c_ib.T @ earth.air_velocity(r, v, vehicle.wind_ned)
    u, vb, wb = v_air[0], v_air[1], v_air[2]
    speed = _safe_norm(v_air)
    alpha = jnp.arctan2(wb, u)
    beta = jnp.arctan2(vb, _safe_norm(jnp.stack([u, wb])))
    atm = vehicle.atmosphere(h)
    rho = atm.density * vehicle.density_scale
    c_nb = earth.ned_to_inertial(r).T @ c_ib
    return FlightCondition(
        altitude=h, airspeed=speed, alpha=alpha, beta=beta, mach=speed / atm.speed_of_sound,
        qbar=0.5 * rho * speed**2, density=rho, rates_air=w - c_ib.T @ earth.rotation_rate(),
        c_ib=c_ib, euler=euler_from_rotation(c_nb), v_air_body=v_air,
    )


def aero_forces_moments(cond: FlightCondition, fins: Float[Array, "4"], vehicle: SixDofVehicle):
    """Aerodynamic force [N] and moment about the centre of mass [N m], body axes.

    Args:
        cond: `FlightCondition` of the state.
        fins: fin deflections [rad] (4).
        vehicle: the `SixDofVehicle`.

    Returns:
        (force (3) [N], moment (3) [N m]).
    """
    aero = vehicle.aero
    speed = jnp.maximum(cond.airspeed, 1e-6)
    rates_hat = cond.rates_air * aero.l_ref / (2.0 * speed)
    co = aero.coefficients6(cond.mach, cond.alpha, cond.beta, cond.altitude, rates_hat, fins)
    qs = cond.qbar * aero.s_ref
    force = qs * jnp.stack([-co.CA, co.CY, -co.CN])
    moment_ref = qs * aero.l_ref * jnp.stack([co.Cl, co.Cm, co.Cn])
    return force, moment_ref - jnp.cross(vehicle.cg_offset, force)


def rigid_body_derivative(
    y: Float[Array, "13"], fins: Float[Array, "4"], vehicle: SixDofVehicle, *, aerodynamics: bool = True
) -> Float[Array, "13"]:
    """Time derivative of the rigid-body state (module docstring).

    Args:
        y: state [r [m], v [m/s], q_IB [-], omega_B [rad/s]] (13).
        fins: fin deflections [rad] (4).
        vehicle: the `SixDofVehicle`.
        aerodynamics: False leaves gravity and inertia only (conservation checks).

    Returns:
        [r_dot [m/s], v_dot [m/s^2], q_dot [1/s], omega_dot [rad/s^2]] (13).

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> veh = SixDofVehicle(aero=paper_six_dof_aero(), mass=900.0, inertia=jnp.eye(3) * 1e3)
        >>> y = initial_rigid_state(veh.earth, altitude=30e3, airspeed=3000.0, alpha=0.02)
        >>> rigid_body_derivative(y, jnp.zeros(4), veh).shape
        (13,)
    """
    moment = jnp.zeros(3, dtype=y.dtype)
    force = jnp.zeros(3, dtype=y.dtype)
    c_ib = None
    if aerodynamics:
        cond = flight_condition(y, vehicle)
        force, moment = aero_forces_moments(cond, fins, vehicle)
        c_ib = cond.c_ib
    return rigid_body_rates(y, force, moment, vehicle, c_ib=c_ib)


def rigid_body_rates(y: Float[Array, "13"], force: Float[Array, "3"], moment: Float[Array, "3"], vehicle: SixDofVehicle, *, c_ib=None) -> Float[Array, "13"]:
    """Time derivative of the rigid-body state for a given body-axis force [N] and moment about
    the centre of mass [N m] (the equations of the module docstring; `rigid_body_derivative`
    evaluates the aerodynamics first). c_ib: C_IB [-] if already known (else from y).

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> veh = SixDofVehicle(aero=paper_six_dof_aero(), mass=900.0, inertia=jnp.eye(3) * 1e3)
        >>> y = initial_rigid_state(veh.earth, altitude=30e3, airspeed=3000.0)
        >>> rigid_body_rates(y, jnp.zeros(3), jnp.zeros(3), veh).shape
        (13,)
    """
    r, v, q, w = y[POSITION], y[VELOCITY], y[QUATERNION], y[RATES]
    c_ib = rotation_matrix(q) if c_ib is None else c_ib
    acc = vehicle.earth.gravity(r) + c_ib @ force / vehicle.mass
    j = vehicle.inertia
    wdot = solve3(j, moment - jnp.cross(w, j @ w))
    qdot = quaternion_rate(q, w, gain=vehicle.quaternion_gain)
    return jnp.concatenate([v, acc, qdot, wdot])


def solve3(a: Float[Array, "3 3"], b: Float[Array, "3"]) -> Float[Array, "3"]:
    """x with a x = b for a 3 x 3 matrix, by the adjugate (elementwise operations: a batched LU
    call per step costs more than the rest of the rigid body under vmap) [units of b / a].

    Example:
        >>> import jax.numpy as jnp
        >>> [round(float(x), 6) for x in solve3(jnp.diag(jnp.array([2.0, 4.0, 5.0])), jnp.array([2.0, 2.0, 1.0]))]
        [1.0, 0.5, 0.2]
    """
    c0, c1, c2 = jnp.cross(a[1], a[2]), jnp.cross(a[2], a[0]), jnp.cross(a[0], a[1])
    det = jnp.dot(a[0], c0)
    return (c0 * b[0] + c1 * b[1] + c2 * b[2]) / det


class SixDofArgs(eqx.Module):
    """`args` of `six_dof_vector_field`: the vehicle and an open-loop fin schedule t [s] -> [rad] (4).

    Attributes:
        vehicle: `SixDofVehicle`. fins: callable t -> fin deflections [rad]. aerodynamics: include them.
    """

    vehicle: SixDofVehicle
    fins: Callable[[Array], Array]
    aerodynamics: bool = eqx.field(static=True, default=True)


def six_dof_vector_field(t, y, args: SixDofArgs):
    """The rigid-body equations in diffrax form ``f(t, y, args)``; see `rigid_body_derivative`.

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> veh = SixDofVehicle(aero=paper_six_dof_aero(), mass=900.0, inertia=jnp.eye(3) * 1e3)
        >>> args = SixDofArgs(vehicle=veh, fins=lambda t: jnp.zeros(4))
        >>> y = initial_rigid_state(veh.earth, altitude=30e3, airspeed=3000.0)
        >>> six_dof_vector_field(0.0, y, args).shape
        (13,)
    """
    return rigid_body_derivative(y, args.fins(t), args.vehicle, aerodynamics=args.aerodynamics)


def initial_rigid_state(
    earth: AbstractEarth,
    *,
    altitude: Float[ArrayLike, ""],
    airspeed: Float[ArrayLike, ""],
    flight_path: Float[ArrayLike, ""] = 0.0,
    heading: Float[ArrayLike, ""] = 0.0,
    alpha: Float[ArrayLike, ""] = 0.0,
    beta: Float[ArrayLike, ""] = 0.0,
    bank: Float[ArrayLike, ""] = 0.0,
    rates: Float[ArrayLike, "3"] = (0.0, 0.0, 0.0),
    north: Float[ArrayLike, ""] = 0.0,
    east: Float[ArrayLike, ""] = 0.0,
    wind_ned: Float[ArrayLike, "3"] = (0.0, 0.0, 0.0),
) -> Float[Array, "13"]:
    """Rigid-body state from flight-path quantities.

    The wind frame is turned from local NED by heading chi, flight-path angle gamma and bank mu
    (3-2-1), the body from the wind frame by (-beta about z, alpha about y); the inertial velocity
    is the air-relative velocity plus the wind and the Earth's surface motion.

    Args:
        earth: the Earth model (its inertial frame).
        altitude: [m]. airspeed: [m/s]. flight_path: gamma [rad], climb positive.
        heading: chi [rad] from north, east positive. alpha: [rad]. beta: [rad]. bank: mu [rad].
        rates: body rates [p, q, r] [rad/s].
        north, east: position over the ground [m] (flat Earth: NED coordinates; sphere: arc
            lengths from latitude = longitude = 0).
        wind_ned: wind [m/s] (NED).

    Returns:
        State [r [m], v [m/s], q_IB [-], omega [rad/s]] (13).

    Example:
        >>> initial_rigid_state(FlatEarth(), altitude=30e3, airspeed=3000.0).shape
        (13,)
    """
    f = lambda x: jnp.asarray(x, dtype=float)  # noqa: E731
    h, speed = f(altitude), f(airspeed)
    q_nw = quaternion_from_euler(f(bank), f(flight_path), f(heading))
    q_wb = quaternion_from_euler(0.0, f(alpha), -f(beta))
    q_nb = quaternion_multiply(q_nw, q_wb)
    v_air_n = speed * rotation_matrix(q_nw)[:, 0]
    if isinstance(earth, FlatEarth):
        r = jnp.stack([f(north), f(east), -h])
    else:
        rad = earth.radius + h
        lat, lon = f(north) / earth.radius, f(east) / earth.radius
        r = rad * jnp.stack([jnp.cos(lat) * jnp.cos(lon), jnp.cos(lat) * jnp.sin(lon), jnp.sin(lat)])
    c_in = earth.ned_to_inertial(r)
    q_ib = quaternion_multiply(quaternion_from_rotation(c_in), q_nb)
    v = c_in @ (v_air_n + f(wind_ned)) + jnp.cross(earth.rotation_rate(), r)
    return jnp.concatenate([r, v, q_ib, f(rates)])


def flight_path_state(y: Float[Array, "13"], earth: AbstractEarth) -> Float[Array, "4"]:
    """[altitude [m], ground speed [m/s], flight-path angle [rad], heading [rad]] of a state
    (velocity relative to the Earth's surface, local NED).

    Example:
        >>> y = initial_rigid_state(FlatEarth(), altitude=30e3, airspeed=3000.0, flight_path=0.1)
        >>> [round(float(x), 3) for x in flight_path_state(y, FlatEarth())]
        [30000.0, 3000.0, 0.1, 0.0]
    """
    r, v = y[POSITION], y[VELOCITY]
    v_rel = earth.ned_to_inertial(r).T @ (v - jnp.cross(earth.rotation_rate(), r))
    speed = _safe_norm(v_rel)
    gamma = jnp.arctan2(-v_rel[2], _safe_norm(v_rel[:2]))
    chi = jnp.arctan2(v_rel[1], v_rel[0])
    return jnp.stack([earth.altitude(r), speed, gamma, chi])
