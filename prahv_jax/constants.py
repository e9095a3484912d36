"""Physical constants and fixed paper data, each with its source.

Everything here is SI. Nothing in the package hard-codes one of these numbers elsewhere.
"""

from __future__ import annotations

# --- Gas and gravity (US Standard Atmosphere 1976, NOAA/NASA/USAF 1976) -----------------
G0: float = 9.80665
"""Standard gravitational acceleration [m/s^2] (US76, also the paper's g)."""
R_AIR: float = 287.05287
"""Specific gas constant of dry air [J/(kg K)] (US76: R* / M0 = 8314.32 / 28.9644)."""
GAMMA_AIR: float = 1.4
"""Ratio of specific heats of air [-] (SPEC section 2)."""
EARTH_RADIUS_M: float = 6_356_766.0
"""Effective earth radius used by US76 for geopotential height [m]."""
SUTHERLAND_BETA: float = 1.458e-6
"""Sutherland constant beta [kg/(m s K^0.5)] (US76 Eq. 51)."""
SUTHERLAND_S_K: float = 110.4
"""Sutherland temperature S [K] (US76 Eq. 51; also the paper's Sh in Eq. 5)."""

# US76 layer bases: geopotential altitude [m], base temperature [K], lapse rate [K/m].
US76_H_BASE_M: tuple[float, ...] = (0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0)
US76_T_BASE_K: tuple[float, ...] = (288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65, 186.946)
US76_LAPSE_K_M: tuple[float, ...] = (-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3, 0.0)
US76_P0_PA: float = 101_325.0
"""Sea-level pressure [Pa] (US76)."""
US76_MAX_GEOMETRIC_ALTITUDE_M: float = 86_000.0
"""Upper end of the US76 lower-atmosphere model implemented here [m] (geometric)."""

# --- Heating ------------------------------------------------------------------------------
SUTTON_GRAVES_K: float = 1.7415e-4
"""Sutton-Graves constant for air [kg^0.5 / m] (Sutton & Graves, NASA TR R-376, 1971)."""
PAPER_HEATING_COEFF_SI: float = 1.52e-3
"""Paper Eq. 10 constant read in W/m^2: q = 1.52e-6 rho^0.5 V^3 is kW/m^2 (SPEC section 4)."""

# --- Paper geometry and reference data (Table 1, SPEC sections 1 and 3) --------------------
PAPER_L1_M: float = 0.8856
"""Nose length [m] (Table 1)."""
PAPER_L2_M: float = 3.5712
"""Station of the frustum end [m] (Table 1)."""
PAPER_L3_M: float = 7.2
"""Body length, station of the base [m] (Table 1; also L_en in Eq. 7)."""
PAPER_RN_M: float = 0.0136
"""Nose-tip sphere radius [m] (Table 1)."""
PAPER_R1_M: float = 0.486 / 2.0
"""Radius at the end of the nose [m] (Table 1 y1 is a diameter, SPEC section 1)."""
PAPER_R2_M: float = 0.9806 / 2.0
"""Body radius [m] (Table 1 y2 is a diameter, SPEC section 1)."""
PAPER_S_REF_M2: float = 0.9755
"""Reference area behind the paper's Eq. 9 fit [m^2] (implied by Eq. 12, SPEC section 3)."""
PAPER_L_REF_M: float = 1.0
"""Reference length behind the paper's Eq. 9 fit [m] (implied by Eq. 12, SPEC section 3)."""
PAPER_XCG_FRACTION: float = 0.7
"""Centre of mass as a fraction of body length used by the paper's data set [-]."""

# --- Paper dynamics cases (Eq. 11-13) -------------------------------------------------------
PAPER_STABILITY_MASS_KG: float = 2900.0
PAPER_STABILITY_INERTIA_KG_M2: float = 1.0e7
PAPER_STABILITY_TRIM_ELEVATOR_DEG: float = 7.5972
PAPER_GLIDE_MASS_KG: float = 900.0
PAPER_GLIDE_QMAX_W_M2: float = 2.8e6
PAPER_GLIDE_CEILING_M: float = 60_000.0

# --- Database / fit / heating (issue 4) -----------------------------------------------------
PAPER_GRID_MACH: tuple[float, float, float] = (2.0, 20.0, 1.0)
"""Paper data-set Mach breakpoints start, stop, step [-] (SPEC section 2 range; step chosen)."""
PAPER_GRID_ALPHA_DEG: tuple[float, float, float] = (-10.0, 10.0, 1.0)
"""Paper data-set angle-of-attack breakpoints [deg] (SPEC section 2 range; step chosen)."""
PAPER_GRID_ELEVATOR_DEG: tuple[float, float, float] = (-20.0, 20.0, 1.0)
"""Paper data-set elevator breakpoints [deg] (SPEC section 2 range; step chosen)."""
PAPER_GRID_ALTITUDE_KM: tuple[float, float, float] = (0.0, 80.0, 5.0)
"""Paper data-set altitude breakpoints [km] (SPEC section 2 range; step chosen)."""
CORRIDOR_MACH: tuple[float, float] = (3.0, 10.0)
"""Flight corridor used to fit the Eq. 10 constant, Mach range [-] (chosen: the glide cases'
speeds, SPEC section 6)."""
CORRIDOR_ALTITUDE_M: tuple[float, float] = (20_000.0, 60_000.0)
"""Flight corridor altitude range [m] (chosen: glide cases' altitudes up to the 60 km ceiling)."""
CORRIDOR_DYNAMIC_PRESSURE_PA: tuple[float, float] = (1.0e3, 2.0e5)
"""Flight corridor dynamic-pressure band [Pa] (chosen: enough lift to glide at 900 kg on the
paper's S_ref, below a typical 200 kPa structural limit)."""
