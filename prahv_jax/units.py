"""Unit conversions. Multiply a value in the named unit by the factor to get SI.

Example:
    >>> from prahv_jax import units
    >>> alpha = 4.0 * units.DEG      # [rad]
    >>> h = 30.0 * units.KM          # [m]
"""

from __future__ import annotations

import math

DEG: float = math.pi / 180.0
"""Degrees to radians [rad/deg]."""
KM: float = 1000.0
"""Kilometres to metres [m/km]."""
FT: float = 0.3048
"""Feet to metres [m/ft]."""
KW_M2: float = 1000.0
"""kW/m^2 to W/m^2."""
