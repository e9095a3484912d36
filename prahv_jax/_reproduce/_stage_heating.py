"""Stage "heating": the Eq. 10 constant fitted to Sutton-Graves along the corridor; Fig. 9a/9b."""

from __future__ import annotations

import numpy as np

from .. import constants as c
from .. import units
from ._context import Context, verdict


def stage_heating(ctx: Context) -> None:
    """Fit Eq. 10's constant, compare with the paper's, draw the corridor (Fig. 9a) and map (Fig. 9b).

    Args:
        ctx: run context.
    """
    import jax.numpy as jnp

    from .._atmosphere import US1976
    from .._heating import FlightCorridor, fit_heating_coefficient, paper_heating_rate, sutton_graves_heating_rate
    from ._figures import plot_heating_corridor

    sec = ctx.report.section("Nose heating: Eq. 10, Figs. 9a and 9b")
    fit = fit_heating_coefficient()
    corridor = FlightCorridor()
    sec.text(
        "SPEC section 4 reads Eq. 10, q_w = 1.52e-6 rho^0.5 V^3, as kW/m^2 (1.52e-3 in W/m^2). The paper's heating platform is "
        "not available, so the constant is re-derived here by fitting q = C sqrt(rho) V^3 to Sutton-Graves stagnation heating "
        f"(k = {c.SUTTON_GRAVES_K} kg^0.5/m, paper nose radius Rn = {c.PAPER_RN_M} m) over the corridor Mach "
        f"{corridor.mach[0]:g}-{corridor.mach[1]:g}, {corridor.altitude[0] / units.KM:g}-{corridor.altitude[1] / units.KM:g} km, "
        f"dynamic pressure {corridor.dynamic_pressure[0]:g}-{corridor.dynamic_pressure[1]:g} Pa ({fit.n_points} points)."
    )
    sec.table(
        ["quantity", "paper", "project", "verdict"],
        [
            ["Eq. 10 constant C [W/m^2 per (kg/m^3)^0.5 (m/s)^3]", fit.paper_coefficient, fit.coefficient,
             verdict(fit.coefficient, fit.paper_coefficient, rtol=0.05, note="Sutton-Graves with Rn = 0.0136 m")],
            ["cold-wall k / sqrt(Rn)", fit.paper_coefficient, fit.cold_wall_coefficient, verdict(fit.cold_wall_coefficient, fit.paper_coefficient, rtol=0.05)],
            ["RMS relative error of the fit [-]", None, fit.rms_relative_error, "—"],
        ],
        caption="Eq. 10: nose heating constant",
    )
    atm = US1976()
    rows = []
    for label, h_km, mach in (("Fig. 8 condition", 20.0, 10.0), ("Eq. 12 point", 30.0, 10.0), ("B(50,10-5,3) start", 50.0, 10.0),
                              ("B(50,10-5,3) end", 5.0, 3.0)):
        h = h_km * units.KM
        v = mach * float(atm(h).speed_of_sound)
        q_p = float(paper_heating_rate(h, v))
        q_sg = float(sutton_graves_heating_rate(h, v))
        rows.append([f"{label}: M {mach:g}, {h_km:g} km", q_p, q_sg, q_p / c.PAPER_GLIDE_QMAX_W_M2, verdict(q_sg, q_p, rtol=0.05)])
    sec.table(["condition", "Eq. 10 (paper constant) [W/m^2]", "Sutton-Graves [W/m^2]", "Eq. 10 / Q_max (2.8e6)", "verdict"], rows,
              caption="Heating at the paper's conditions")
    ctx.results["heating"] = {"coefficient": fit.coefficient, "paper": fit.paper_coefficient}
    h, v, m = corridor.sample()
    q_sg = np.asarray(sutton_graves_heating_rate(jnp.asarray(h), jnp.asarray(v)))
    q_fit = np.asarray(paper_heating_rate(jnp.asarray(h), jnp.asarray(v), coefficient=fit.coefficient))
    q_pap = np.asarray(paper_heating_rate(jnp.asarray(h), jnp.asarray(v)))
    png = plot_heating_corridor(ctx.path("figures/fig09a_heating_corridor.png"), m, h / units.KM, q_fit, q_sg, q_pap)
    ctx.add_figure(sec, png, "Fig. 9a: Eq. 10 against Sutton-Graves along the flight corridor (left), the corridor points (right)")
    try:
        from ..plotting._heating import plot_heating_map
    except ImportError as exc:  # pragma: no cover
        sec.text(f"Fig. 9b not drawn: {exc}")
        return
    png = plot_heating_map(ctx.path("figures/fig09b_heating_map.png"), point=(10.0, 20.0), force=True)
    ctx.add_figure(sec, png, "Fig. 9b: log10 of the Eq. 10 heating rate over Mach and altitude (Fig. 8 condition marked)")
