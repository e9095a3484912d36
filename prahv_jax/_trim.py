"""Pitch trim: the elevator that gives Cm = 0 at (Mach, alpha, altitude).

Newton iterations in JAX, elementwise over any batch shape, wrapped in `jax.lax.custom_root`
so derivatives of the trimmed elevator follow from the implicit function theorem
(d delta/d x = -(dCm/dx) / (dCm/d delta)) rather than by unrolling the iterations.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from . import units
from ._aero._model import AbstractAeroModel
from ._custom_types import Array, ArrayLike, Float
from ._errors import PrahvFailure


def trim_elevator(
    aero: AbstractAeroModel,
    mach: Float[ArrayLike, "*batch"],
    alpha: Float[ArrayLike, "*batch"],
    altitude: Float[ArrayLike, "*batch"],
    *,
    initial: Float[ArrayLike, "*batch"] | float = 0.0,
    iterations: int = 12,
    search_limit: float = 60.0 * units.DEG,
) -> Float[Array, "*batch"]:
    """Elevator [rad] with Cm(mach, alpha, elevator, altitude) = 0, elementwise.

    Args:
        aero: aero model.
        mach: Mach number [-].
        alpha: angle of attack [rad].
        altitude: geometric altitude [m].
        initial: starting guess [rad].
        iterations: Newton iterations (static).
        search_limit: Newton iterates are kept in [-search_limit, search_limit] [rad].

    Returns:
        Trim elevator [rad] of the broadcast shape. Where no root exists inside the search
        limits the result sits at a limit; use `check_trim` at the API boundary.

    Example:
        >>> from prahv_jax import paper_model
        >>> d = trim_elevator(paper_model(), 10.0, 1.0 * units.DEG, 30e3)
        >>> round(float(d) / units.DEG, 3)
        7.597
    """
    mach, alpha, altitude = jnp.broadcast_arrays(
        *(jnp.asarray(x, dtype=jnp.result_type(x, float)) for x in (mach, alpha, altitude))
    )
    x0 = jnp.broadcast_to(jnp.asarray(initial, dtype=mach.dtype), mach.shape)

    def cm(d):
        return aero.coefficients(mach, alpha, d, altitude).Cm

    def solve(f, d0):
        def body(_, d):
            val, slope = jax.jvp(f, (d,), (jnp.ones_like(d),))
            tiny = 1e-12
            safe = jnp.where(jnp.abs(slope) > tiny, slope, jnp.where(slope >= 0, tiny, -tiny))
            return jnp.clip(d - val / safe, -search_limit, search_limit)

        return jax.lax.fori_loop(0, iterations, body, d0)

    def tangent_solve(g, y):
        # Cm is elementwise in the elevator, so the jacobian is diagonal.
        return y / g(jnp.ones_like(y))

    return jax.lax.custom_root(cm, x0, solve, tangent_solve)


def check_trim(
    aero: AbstractAeroModel,
    mach,
    alpha,
    altitude,
    elevator,
    *,
    elevator_limit: float | None = None,
    tolerance: float = 1e-8,
) -> None:
    """Raise `PrahvFailure` where `elevator` [rad] is not a trim inside the elevator range.

    Args:
        aero: aero model.
        mach, alpha [rad], altitude [m]: the condition.
        elevator: candidate trim [rad].
        elevator_limit: largest |elevator| allowed [rad]; default the model's envelope.
        tolerance: largest |Cm| accepted as trimmed [-].
    """
    lo, hi = aero.envelope.elevator if elevator_limit is None else (-elevator_limit, elevator_limit)
    cm = np.asarray(aero.coefficients(mach, alpha, elevator, altitude).Cm)
    d = np.asarray(elevator)
    bad = ~((np.abs(cm) <= tolerance) & (d >= lo - 1e-12) & (d <= hi + 1e-12))
    if np.any(bad):
        i = np.unravel_index(np.argmax(bad), bad.shape) if bad.ndim else ()
        m_ = np.broadcast_to(np.asarray(mach, float), bad.shape)[i]
        a_ = np.broadcast_to(np.asarray(alpha, float), bad.shape)[i]
        h_ = np.broadcast_to(np.asarray(altitude, float), bad.shape)[i]
        raise PrahvFailure(
            f"no pitch trim inside the elevator range [{lo / units.DEG:g}, {hi / units.DEG:g}] deg at "
            f"Mach {m_:g}, alpha {a_ / units.DEG:g} deg, altitude {h_ / units.KM:g} km "
            f"(Newton ended at {np.atleast_1d(d)[np.argmax(np.atleast_1d(bad))] / units.DEG:.3f} deg, "
            f"|Cm| = {np.abs(np.atleast_1d(cm)[np.argmax(np.atleast_1d(bad))]):.3g})"
        )
