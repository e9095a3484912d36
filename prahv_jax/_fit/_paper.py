"""The paper's fitted model: Eq. 8 forms with the printed Eq. 9 coefficients.

S_ref = 0.9755 m^2 and L_ref = 1 m (SPEC section 3: implied by the paper's Eq. 12). Valid over
the paper's data set: Mach 2-20, alpha -10..10 deg, elevator -20..20 deg, altitude 0-80 km.
"""

from __future__ import annotations

import jax
import numpy as np

from .. import constants as c
from .. import units
from .._aero._model import Envelope
from ._polynomial import Basis, PolynomialAeroModel

# Exponents on (Mach, alpha_deg, elevator_deg, H_km), in the order of Eq. 8.
PAPER_BASIS_CL: Basis = (
    (2, 0, 0, 0), (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 3, 0), (0, 0, 2, 0), (0, 0, 1, 0), (0, 1, 1, 0), (0, 0, 0, 0),
)
PAPER_BASIS_CD: Basis = (
    (2, 0, 0, 0), (1, 0, 0, 0), (0, 2, 0, 0), (0, 1, 0, 0), (0, 0, 2, 0), (0, 0, 1, 0), (0, 1, 1, 0), (0, 0, 0, 1),
    (0, 0, 0, 0),
)
PAPER_BASIS_CM: Basis = (
    (2, 0, 0, 0), (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 3, 0), (0, 0, 2, 0), (0, 0, 1, 0), (0, 1, 1, 0), (0, 0, 0, 1),
    (0, 0, 0, 0),
)

# Eq. 9 as printed.
PAPER_COEF_A: tuple[float, ...] = (
    -3.78046238064082e-06, 0.000127277324253248, 0.0374144130261035, 9.80441547014421e-06,
    -2.15046985750635e-07, 0.00460072818180406, -5.00461946588615e-06, 0.00726766542956915,
)
PAPER_COEF_B: tuple[float, ...] = (
    0.000628445665793072, -0.0173353487394285, 0.000966644232057383, 0.000632302167887976,
    0.000235495442102079, -8.50034940855780e-06, 0.000366887347544208, 3.66086135459709e-05,
    0.149767920614365,
)
PAPER_COEF_C: tuple[float, ...] = (
    -1.15155410551467e-05, 0.000424997398866636, 0.0532370917577559, -1.83350642091320e-05,
    -5.12209384489568e-07, -0.00829204196445136, 7.88954058887451e-06, 5.27361418925611e-09,
    0.0145120939976004,
)

# Table 2 as printed: R^2, F, p, error variance.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "CL": {"r2": 0.9948, "f_statistic": 1.305e6, "p_value": 0.0, "error_variance": 2.015e-4},
    "CD": {"r2": 0.9858, "f_statistic": 4.107e5, "p_value": 0.0, "error_variance": 3.065e-5},
    "Cm": {"r2": 0.9929, "f_statistic": 8.259e5, "p_value": 0.0, "error_variance": 6.317e-4},
}

PAPER_ENVELOPE = Envelope(
    mach=(2.0, 20.0),
    alpha=(-10.0 * units.DEG, 10.0 * units.DEG),
    elevator=(-20.0 * units.DEG, 20.0 * units.DEG),
    altitude=(0.0, 80.0 * units.KM),
)


def paper_model() -> PolynomialAeroModel:
    """The paper's Eq. 8-9 aero model (S_ref = 0.9755 m^2, L_ref = 1 m, x_cg = 0.7 L).

    Returns:
        A `PolynomialAeroModel` usable wherever an aero model is expected.

    Example:
        >>> m = paper_model()
        >>> c = m.coefficients_deg(10.0, 1.0, 7.5972, 30.0)
        >>> round(float(c.Cm), 5)  # the printed trim 7.5972 deg needs H in metres (_reproduce/_paper_reading)
        -0.00016
    """
    return PolynomialAeroModel(
        basis_cl=PAPER_BASIS_CL,
        basis_cd=PAPER_BASIS_CD,
        basis_cm=PAPER_BASIS_CM,
        coef_cl=jax.device_put(np.asarray(PAPER_COEF_A)),  # device_put: jnp.asarray would compile an eager program
        coef_cd=jax.device_put(np.asarray(PAPER_COEF_B)),
        coef_cm=jax.device_put(np.asarray(PAPER_COEF_C)),
        s_ref=c.PAPER_S_REF_M2,
        l_ref=c.PAPER_L_REF_M,
        valid=PAPER_ENVELOPE,
        name="paper",
    )
