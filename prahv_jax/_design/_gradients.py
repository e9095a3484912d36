"""End-to-end design gradients: geometry parameters -> mesh -> panel aero -> trim and stability.

A *design vector* ``x`` holds a chosen subset of the parameters in `DESIGN_PARAMETERS` (SI units,
the exponent dimensionless, the hinge and the centre of mass as fractions). `design_geometry`
maps it onto a `GeometryParams` and an x_cg fraction, and `design_quantities` evaluates, at one
flight condition, everything a designer reads off the panel model:

* CL, CD, L/D and Cm at a given elevator (default 0);
* the pitch-trim elevator (Cm = 0), differentiated by the implicit function theorem inside
  `trim_elevator` (``jax.lax.custom_root``);
* the static-stability derivative dCm/dCL at that trim (`static_stability`).

All of it is one pure JAX function of ``x`` (the mesh topology is static, the vertices are
smooth in the parameters), so `design_jacobian` is `jax.jacfwd` of it: forward mode, one
tangent per design parameter, which is cheaper than reverse mode for a handful of inputs and
many outputs. `central_difference_jacobian` gives the finite-difference reference every test
compares with.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .._aero._panel_model import PanelAeroModel
from .._aero._pressure import AbstractPressureModel, DahlemBuck
from .._custom_types import Array, ArrayLike, Float
from .._errors import PrahvInputError
from .._geometry._assembly import Resolution, build_mesh
from .._geometry._parameters import GeometryParams
from .._stability import static_stability
from .._trim import trim_elevator

DESIGN_PARAMETERS: tuple[str, ...] = (
    "n", "R1", "fin_root_chord", "fin_tip_chord", "fin_span", "fin_hinge_fraction", "x_cg",
)
"""Names a design vector may hold: nose exponent n [-], nose-end radius R1 [m], fin root chord,
tip chord and span [m], hinge position as a fraction of the root chord [-], centre of mass as a
fraction of the body length [-]."""

QUANTITY_NAMES: tuple[str, ...] = ("CL", "CD", "L_over_D", "Cm", "trim_elevator", "dCm_dCL")
"""Outputs of `design_quantities`, in order."""

TEST_RESOLUTION: Resolution = Resolution(16, 16, 4, 2)
"""A very coarse mesh (~700 triangles) for tests and quick studies; gradients are exact for it."""


class DesignQuantities(NamedTuple):
    """Aero, trim and stability quantities of one design at one condition (all [-] or [rad]).

    Attributes:
        CL, CD, Cm: coefficients at the given elevator [-] (panel-model references
            S_ref = pi R2^2, L_ref = body length, about x_cg).
        L_over_D: CL / CD [-].
        trim_elevator: elevator with Cm = 0 at that alpha [rad].
        dCm_dCL: static-stability derivative at the trim elevator [-] (> 0 unstable).
    """

    CL: Array
    CD: Array
    L_over_D: Array
    Cm: Array
    trim_elevator: Array
    dCm_dCL: Array

    def stacked(self) -> Float[Array, " quantity"]:
        """The quantities as one vector in `QUANTITY_NAMES` order."""
        return jnp.stack(list(self))


def check_design_names(names: Sequence[str]) -> tuple[str, ...]:
    """Validate a list of design-parameter names (subset of `DESIGN_PARAMETERS`, no repeats).

    Raises:
        PrahvInputError: an unknown or repeated name.

    Example:
        >>> check_design_names(["n", "fin_span"])
        ('n', 'fin_span')
    """
    names = tuple(names)
    for nm in names:
        if nm not in DESIGN_PARAMETERS:
            raise PrahvInputError(f"unknown design parameter {nm!r} (valid: {', '.join(DESIGN_PARAMETERS)})")
    if len(set(names)) != len(names):
        raise PrahvInputError(f"repeated design parameter in {names}")
    return names


def design_vector(
    names: Sequence[str], base: GeometryParams | None = None, x_cg: float = c.PAPER_XCG_FRACTION
) -> Float[Array, " p"]:
    """The design vector of `base` (default `GeometryParams()`) for the given names.

    Args:
        names: design-parameter names (`DESIGN_PARAMETERS`).
        base: geometry [m, rad].
        x_cg: centre of mass as a fraction of the body length [-].

    Example:
        >>> print(design_vector(["n", "x_cg"]))
        [0.75 0.7 ]
    """
    base = GeometryParams() if base is None else base
    names = check_design_names(names)
    return jnp.asarray([float(x_cg) if nm == "x_cg" else float(getattr(base, nm)) for nm in names], dtype=float)


def design_geometry(
    x: Float[ArrayLike, " p"],
    names: Sequence[str],
    *,
    base: GeometryParams | None = None,
    x_cg: float = c.PAPER_XCG_FRACTION,
) -> tuple[GeometryParams, Float[Array, ""]]:
    """Map a design vector onto geometry parameters and an x_cg fraction (differentiable).

    Args:
        x: design values in the order of `names` (SI, fractions [-]).
        names: design-parameter names (static).
        base: geometry supplying every parameter not in `names`.
        x_cg: centre of mass [-] when "x_cg" is not in `names`.

    Returns:
        ``(params, x_cg)``.

    Example:
        >>> p, xcg = design_geometry(jnp.array([0.7]), ["n"])
        >>> print(p.n, xcg)
        0.7 0.7
    """
    base = GeometryParams() if base is None else base
    x = jnp.asarray(x, dtype=float)
    fields = [nm for nm in names if nm != "x_cg"]
    values = [x[i] for i, nm in enumerate(names) if nm != "x_cg"]
    params = base
    if fields:
        params = eqx.tree_at(lambda p: [getattr(p, f) for f in fields], base, values, is_leaf=lambda v: v is None)
    xcg = x[list(names).index("x_cg")] if "x_cg" in names else jnp.asarray(x_cg, dtype=float)
    return params, xcg


def panel_model_of(
    params: GeometryParams,
    x_cg: Float[ArrayLike, ""] = c.PAPER_XCG_FRACTION,
    *,
    resolution: str | Resolution = "coarse",
    pressure_model: AbstractPressureModel = DahlemBuck(),
    **options,
) -> PanelAeroModel:
    """A `PanelAeroModel` of a (possibly traced) geometry: the differentiable mesh -> aero link.

    Args:
        params: geometry [m, rad].
        x_cg: centre of mass as a fraction of the body length [-].
        resolution: mesh resolution (static).
        pressure_model: pressure model.
        **options: other `PanelAeroModel` options (s_ref [m^2], l_ref [m], friction, ...).

    Example:
        >>> m = panel_model_of(GeometryParams(n=0.7), resolution=TEST_RESOLUTION)
        >>> m.n_tri > 0
        True
    """
    mesh = build_mesh(params, 0.0, resolution=resolution)
    return PanelAeroModel(mesh, pressure_model=pressure_model, x_cg=x_cg, **options)


def design_quantities(
    x: Float[ArrayLike, " p"],
    names: Sequence[str],
    *,
    mach: float = 10.0,
    alpha: float = 1.0 * np.pi / 180.0,
    altitude: float = 30.0e3,
    elevator: float = 0.0,
    base: GeometryParams | None = None,
    x_cg: float = c.PAPER_XCG_FRACTION,
    resolution: str | Resolution = "coarse",
    pressure_model: AbstractPressureModel = DahlemBuck(),
) -> DesignQuantities:
    """CL, CD, L/D, Cm, trim elevator and dCm/dCL of a design at one condition (pure, differentiable).

    Args:
        x: design vector (order of `names`).
        names: design-parameter names (static).
        mach: Mach number [-].
        alpha: angle of attack [rad].
        altitude: geometric altitude [m].
        elevator: elevator for CL, CD, Cm [rad].
        base: geometry for the parameters not in `names`.
        x_cg: centre of mass [-] when not a design parameter.
        resolution: mesh resolution (static).
        pressure_model: pressure model.

    Returns:
        `DesignQuantities`.

    Example:
        >>> q = design_quantities(jnp.array([0.75]), ("n",), resolution=TEST_RESOLUTION)
        >>> bool(q.dCm_dCL > 0)  # statically unstable at x_cg = 0.7 L
        True
    """
    params, xcg = design_geometry(x, names, base=base, x_cg=x_cg)
    model = panel_model_of(params, xcg, resolution=resolution, pressure_model=pressure_model)
    coef = model.coefficients(mach, alpha, elevator, altitude)
    cd_safe = jnp.where(jnp.abs(coef.CD) > 1e-12, coef.CD, 1e-12)
    d_trim = trim_elevator(model, mach, alpha, altitude)
    stab = static_stability(model, mach, alpha, altitude, elevator=d_trim)
    return DesignQuantities(
        CL=coef.CL, CD=coef.CD, L_over_D=coef.CL / cd_safe, Cm=coef.Cm, trim_elevator=d_trim, dCm_dCL=stab
    )


def design_jacobian(
    x: Float[ArrayLike, " p"], names: Sequence[str], **kwargs
) -> tuple[DesignQuantities, Float[Array, "quantity p"]]:
    """Values and forward-mode Jacobian of `design_quantities` with respect to the design vector.

    Args:
        x: design vector. names: its names (static).
        **kwargs: keyword options of `design_quantities` (condition, resolution, ...).

    Returns:
        ``(quantities, J)`` with ``J[i, j] = d quantity_i / d x_j`` in `QUANTITY_NAMES` order.

    Example:
        >>> q, J = design_jacobian(jnp.array([0.75]), ("n",), resolution=TEST_RESOLUTION)
        >>> J.shape
        (6, 1)
    """
    f = lambda xx: design_quantities(xx, names, **kwargs).stacked()  # noqa: E731
    x = jnp.asarray(x, dtype=float)
    val, jac = _jit_value_and_jacfwd(f, x)
    return DesignQuantities(*val), jac


def _value_and_jacfwd(f, x):
    pushfwd = lambda t: jax.jvp(f, (x,), (t,))  # noqa: E731
    y, cols = jax.vmap(pushfwd, out_axes=(None, -1))(jnp.eye(x.shape[0], dtype=x.dtype))
    return y, cols


def _jit_value_and_jacfwd(f, x):
    return jax.jit(_value_and_jacfwd, static_argnums=0)(f, x)


def central_difference_jacobian(
    f, x: Float[ArrayLike, " p"], steps: Float[ArrayLike, " p"] | float
) -> Float[np.ndarray, "out p"]:
    """Central finite-difference Jacobian (f(x + h e_j) - f(x - h e_j)) / (2 h_j) on the host.

    Args:
        f: function of a vector returning a vector (or scalar).
        x: point.
        steps: step per component (same units as x).

    Returns:
        NumPy array (out, p).

    Example:
        >>> central_difference_jacobian(lambda v: v**2, np.array([3.0]), 1e-3)
        array([[6.]])
    """
    x = np.asarray(x, dtype=float)
    h = np.broadcast_to(np.asarray(steps, dtype=float), x.shape)
    cols = []
    for j in range(x.shape[0]):
        e = np.zeros_like(x)
        e[j] = h[j]
        cols.append((np.atleast_1d(np.asarray(f(x + e))) - np.atleast_1d(np.asarray(f(x - e)))) / (2.0 * h[j]))
    return np.stack(cols, axis=-1)


def relative_error(actual, reference, *, floor: float = 0.0) -> float:
    """max |actual - reference| / max(|reference|, floor) elementwise [-] (host float).

    Example:
        >>> relative_error(np.array([1.01]), np.array([1.0]))
        0.01...
    """
    a, r = np.asarray(actual, float), np.asarray(reference, float)
    den = np.maximum(np.abs(r), floor)
    den = np.where(den > 0, den, 1.0)
    return float(np.max(np.abs(a - r) / den))
