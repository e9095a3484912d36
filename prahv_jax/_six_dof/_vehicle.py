"""The default 6-DOF vehicle and closed loop: mass properties from the geometry, the autopilot
designed on it, guidance constants from its aerodynamics.

Mass properties (SPEC section 7): a uniform solid filling the closed mesh of the default
geometry, scaled to the case's mass (`prahv_jax._geometry._mass_properties.mass_properties`, the
project's differentiable divergence-theorem integrals), inertia about its centre of mass turned to
the DATCOM body axes by `to_body_axes` (x_b = -x, y_b = y, z_b = -z of the mesh).

Aerodynamics (default): the fitted 6-DOF model of the panel engine's tables
(`_fitted_aero.fitted_six_dof_aero`) with its moment reference at that same centre of mass (the
uniform solid's x_cg = 0.621 L, not the paper's 0.7 L), so the default `cg_offset` is the small
residual between the solid's centre and the reference point (z, and round-off in x). At this
balance the airframe is statically stable in pitch and yaw (Cm_alpha < 0; the autopilot's design
points report the open-loop poles). `paper_six_dof_aero` (the paper's longitudinal fit with an
analytic yaw/roll/damping extension, x_cg = 0.7 L, statically unstable) stays available as the
explicitly named development model; `panel_six_dof_aero` puts the panel engine itself in the loop.

Atmosphere of the flight: the exact piecewise US1976 (the planner's `SmoothUS1976` rounds its
lapse-rate corners for the optimiser and differs by < 0.26 % in density; the guidance absorbs it).
"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .. import units
from .._custom_types import Array, Float
from ._actuators import AbstractActuator, SecondOrderActuator
from .._aero._fin_mixing import fins_from_channels
from ._aero6 import AbstractSixDofAero
from ._autopilot import LqrWeights, design_autopilot
from ._closed_loop import ClosedLoop, GlidePlan, TrackingGuidance, make_plan
from ._rigid_body import SixDofVehicle
from .._geometry._assembly import build_mesh
from .._geometry._mass_properties import UniformSolid, mass_properties, to_body_axes
from .._geometry._quantities import mesh_properties
from ._fitted_aero import fitted_six_dof_aero, geometric_x_cg
from .._geometry._parameters import GeometryParams
from .._atmosphere import US1976
from ._autopilot import DEFAULT_ALTITUDE_GRID_KM, DEFAULT_MACH_GRID
from .._dynamics import PointMassArgs, point_mass_vector_field
from .._trim import trim_elevator

_BODY_FROM_GEOMETRY = np.diag([-1.0, 1.0, -1.0])


def geometry_mass_properties(mass: float, *, params=None, resolution: str = "coarse") -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (mesh frame) [m] and inertia tensor about it (body axes) [kg m^2] of the
    uniform solid filling the vehicle's mesh, scaled to `mass` [kg] (`mass_properties`, `to_body_axes`).

    Example:
        >>> cg, inertia = geometry_mass_properties(900.0)
        >>> round(float(cg[0]), 2), inertia.shape
        (4.47, (3, 3))
    """
    props = mass_properties(build_mesh(GeometryParams() if params is None else params, resolution=resolution), UniformSolid(mass=float(mass)))
    return np.asarray(props.center_of_mass), np.asarray(to_body_axes(props).inertia)


def reference_cg_offset(x_cg: float, *, params=None, resolution: str = "coarse") -> np.ndarray:
    """Centre of mass of the uniform solid minus the aero moment reference (x_cg L from the nose,
    on the axis), body axes [m] (3); x_cg [-] is a fraction of the body length.

    Example:
        >>> bool(np.allclose(reference_cg_offset(geometric_x_cg()), 0.0, atol=1e-6))  # the centre of mass is the reference
        True
    """
    mesh = build_mesh(GeometryParams() if params is None else params, resolution=resolution)
    cg = np.asarray(mass_properties(mesh, 1.0).center_of_mass)
    x0 = float(np.min(np.asarray(mesh.vertices)[:, 0]))
    ref = np.array([x0 + float(x_cg) * float(mesh_properties(mesh).length), 0.0, 0.0])
    return _BODY_FROM_GEOMETRY @ (cg - ref)


def glide_vehicle(
    aero: AbstractSixDofAero | None = None,
    *,
    mass: float = c.PAPER_GLIDE_MASS_KG,
    inertia: Float[Array, "3 3"] | None = None,
    **kwargs,
) -> SixDofVehicle:
    """The 6-DOF glide vehicle: `aero` (default `fitted_six_dof_aero()`, the panel engine's fitted
    tables about the uniform solid's centre of mass, with `cg_offset` = `reference_cg_offset`), the
    glide mass (900 kg) and the geometry's uniform-solid inertia unless `inertia` [kg m^2] is given.

    Args:
        aero: six-coefficient model. mass: [kg]. inertia: 3 x 3 [kg m^2] or None.
        kwargs: further `SixDofVehicle` fields (atmosphere, earth, wind_ned, cg_offset [m], ...).

    Example:
        >>> veh = glide_vehicle(inertia=jnp.diag(jnp.array([100.0, 2600.0, 2600.0])))
        >>> float(veh.mass)
        900.0
    """
    if aero is None:
        aero = fitted_six_dof_aero()
        kwargs.setdefault("cg_offset", jnp.asarray(reference_cg_offset(geometric_x_cg())))
    if inertia is None:
        inertia = geometry_mass_properties(mass)[1]
    kwargs.setdefault("atmosphere", US1976())
    return SixDofVehicle(aero=aero, mass=mass, inertia=jnp.asarray(inertia, dtype=float), **kwargs)


def aero_slopes(aero: AbstractSixDofAero, *, mach: float, altitude: float, alpha: float = 0.0) -> tuple[Array, Array]:
    """(CN_alpha, CY_beta) [1/rad] at (Mach [-], altitude [m], alpha [rad]) by autodiff.

    Example:
        >>> from prahv_jax._six_dof._aero6 import paper_six_dof_aero
        >>> cn_a, cy_b = aero_slopes(paper_six_dof_aero(), mach=8.0, altitude=30e3)
        >>> float(cn_a) > 0 > float(cy_b)
        True
    """
    z3, f4 = jnp.zeros(3), fins_from_channels(0.0, 0.0, 0.0)
    cn_a = jax.grad(lambda a: aero.coefficients6(mach, a, 0.0, altitude, z3, f4).CN)(jnp.asarray(alpha, dtype=float))
    cy_b = jax.grad(lambda b: aero.coefficients6(mach, alpha, b, altitude, z3, f4).CY)(jnp.asarray(0.0))
    return cn_a, cy_b


DEFAULT_ACTUATOR = SecondOrderActuator(natural_frequency=200.0, damping_ratio=0.7, position_limit=c.FIN_TRAVEL_DEG * units.DEG, rate_limit=400.0 * units.DEG)
"""Fin actuator of the default closed loop: 200 rad/s (32 Hz), zeta 0.7, +-30 deg (`FIN_TRAVEL_DEG`,
the mesh's fin travel and the flight tables' edge), 400 deg/s (chosen: a fast electromechanical
fin servo; the airframe at the uniform solid's centre of mass is statically unstable at small
alpha, divergence ~10 rad/s at 30 km and Mach 10 and ~35 rad/s at the glide's 5 km end, and the
loops that stabilise it need a servo several times faster). `simulate` integrates its linear
part exactly, so its stiffness costs no steps."""


def nominal_closed_loop(
    plan: GlidePlan,
    *,
    vehicle: SixDofVehicle | None = None,
    actuator: AbstractActuator = DEFAULT_ACTUATOR,
    weights: LqrWeights = LqrWeights(),
    mach_grid=None,
    altitude_grid_km=None,
):
    """Vehicle, designed autopilot and tracking guidance for a plan.

    Args:
        plan: `GlidePlan`.
        vehicle: `SixDofVehicle` (default `glide_vehicle()`).
        actuator: fin actuator.
        weights: `LqrWeights`.
        mach_grid: schedule Mach breakpoints [-] (default `DEFAULT_MACH_GRID`).
        altitude_grid_km: schedule altitude breakpoints [km] (default `DEFAULT_ALTITUDE_GRID_KM`).

    Returns:
        (`ClosedLoop`, list of `PointDesign`).

    Example:
        >>> callable(nominal_closed_loop)
        True
    """
    vehicle = glide_vehicle() if vehicle is None else vehicle
    autopilot, points = design_autopilot(
        vehicle, mach_grid=DEFAULT_MACH_GRID if mach_grid is None else mach_grid,
        altitude_grid_km=DEFAULT_ALTITUDE_GRID_KM if altitude_grid_km is None else altitude_grid_km, weights=weights,
    )
    p0 = plan.at(plan.time[0])
    mach0 = p0["speed"] / vehicle.atmosphere(p0["altitude"]).speed_of_sound
    cn_a, cy_b = aero_slopes(vehicle.aero, mach=mach0, altitude=p0["altitude"], alpha=p0["alpha"])
    guidance = TrackingGuidance(plan=plan, mass=vehicle.mass, s_ref=vehicle.aero.s_ref, cn_alpha=cn_a, cy_beta=cy_b)
    return ClosedLoop(vehicle=vehicle, actuator=actuator, autopilot=autopilot, guidance=guidance), points


def point_mass_plan(vehicle_3dof, *, altitude: float, speed: float, flight_path: float, alpha: float, t_final: float, n: int = 101) -> GlidePlan:
    """A simple plan for tests and demos: Eq. 13 flown at constant alpha [rad] with the pitch trim.

    Args:
        vehicle_3dof: longitudinal `Vehicle` (aero, mass).
        altitude: [m]. speed: [m/s]. flight_path: [rad]. alpha: [rad]. t_final: [s]. n: samples.

    Returns:
        `GlidePlan`.

    Example:
        >>> import prahv_jax as pj
        >>> plan = point_mass_plan(pj.Vehicle(aero=pj.paper_model(), mass=900.0), altitude=30e3, speed=3000.0, flight_path=0.0, alpha=0.03, t_final=5.0, n=6)
        >>> plan.time.shape
        (6,)
    """
    ts = jnp.linspace(0.0, t_final, n)
    args = PointMassArgs(vehicle=vehicle_3dof, alpha=lambda t: jnp.asarray(alpha, dtype=float))
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(point_mass_vector_field), diffrax.Tsit5(), 0.0, t_final, 0.05,
        jnp.array([altitude, speed, flight_path], dtype=float), args=args, saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-8),
    )
    h, v, g = sol.ys[:, 0], sol.ys[:, 1], sol.ys[:, 2]
    mach = v / vehicle_3dof.atmosphere(h).speed_of_sound
    a = jnp.full_like(h, alpha)
    de = trim_elevator(vehicle_3dof.aero, mach, a, h)
    x = jnp.concatenate([jnp.zeros(1), jnp.cumsum(0.5 * (v[1:] * jnp.cos(g[1:]) + v[:-1] * jnp.cos(g[:-1])) * jnp.diff(ts))])
    return make_plan(ts, altitude=h, speed=v, flight_path=g, alpha=a, elevator=de, downrange=x)
